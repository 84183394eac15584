"""Shared fixtures of the mission tests: small seeded networks on open water."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armpa_opt.mission import OperationNetwork, Task, generate_network
from armpa_opt.world import GridMap

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def water() -> GridMap:
    return GridMap.all_water()


def small_network(
    seed: int, k: int, *, frac: float = 0.3, tasks: int | None = None, map_: GridMap | None = None
) -> OperationNetwork:
    """A seeded k-node network whose budget binds: max(1.1 x fastest, frac x total time)."""
    net = generate_network(
        map_ or GridMap.all_water(),
        n_nodes=k,
        seed=seed,
        n_tasks=max(3, k) if tasks is None else tasks,
    )
    return net.replace(budget=max(1.1 * net.shortest_time(), frac * float(net.times.sum())))


def toy_network(budget: float = 100.0) -> OperationNetwork:
    """Hand-made 5-node network (speed 1, z = 0) with known routes.

    0 = S, 4 = D. Edges: 0-1 (task), 1-4, 0-2, 2-3 (task), 3-4, 0-4.
    """
    pos = [[0, 0, 0], [10, 0, 0], [0, 10, 0], [10, 10, 0], [20, 0, 0]]
    edges = [(0, 1), (1, 4), (0, 2), (2, 3), (3, 4), (0, 4)]
    tasks = [Task(5.0, 50.0, 5.0), None, None, Task(9.0, 10.0, 1.0), None, None]
    return OperationNetwork(pos, edges, start=0, end=4, budget=budget, speed=1.0, tasks=tasks)


def tour_network(net: OperationNetwork, frac: float = 0.3) -> OperationNetwork:
    """``net`` as a depot tour from its start, the budget binding (``frac`` of all edge time)."""
    return net.replace(end=net.start, budget=frac * float(net.times.sum()))


def scored_tour(seed: int, k: int) -> OperationNetwork:
    """A complete graph with node scores and TSPLIB EUC_2D times (nint), depot 0.

    The budget is half the length of a nearest-neighbour tour of all nodes, as
    OPLib sets its cost limits from the TSP optimum.
    """
    rng = np.random.default_rng(seed)
    xy = rng.integers(0, 100, (k, 2)).astype(float)
    iu, ju = np.triu_indices(k, 1)
    times = np.floor(np.hypot(*(xy[iu] - xy[ju]).T) + 0.5)
    D = np.zeros((k, k))
    D[iu, ju] = D[ju, iu] = times
    tour, left = [0], set(range(1, k))
    while left:
        nxt = min(left, key=lambda j: D[tour[-1], j])
        tour.append(nxt)
        left.remove(nxt)
    length = sum(D[a, b] for a, b in zip(tour, tour[1:] + [0], strict=True))
    return OperationNetwork(
        xy, list(zip(iu.tolist(), ju.tolist(), strict=True)), start=0, end=0, budget=0.5 * length,
        speed=1.0, scores=rng.integers(1, 100, k).astype(float), neutral_weight=0.0,
        edge_times=times,
    )
