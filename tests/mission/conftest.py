"""Shared fixtures of the mission tests: small seeded networks on open water."""

from __future__ import annotations

from pathlib import Path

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
