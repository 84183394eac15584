"""Mission edge times t_ij in a current (the mission model of 5-3 with the motion layer's time).

The book's mission model times an edge as ``t_ij = d_ij/|υ| + δ_ij``: still
water. :func:`current_travel_times` instead marches the straight edge through
a current field with the motion layer's kinematics (the crab model by
default, :func:`armpa_opt.motion.kinematics.march`), as the vehicle would fly
it. The mission network is undirected, so an edge's time is the mean of its
two directions; an edge the vehicle cannot make good in either direction gets
the time of its floor speed, which keeps the planners away from it.

:class:`TimedNetwork` is an operation network whose ``times`` are such travel
times plus the task durations; every mission solver reads ``times`` (or the
matrices and graph derived from it), so it plans with them unchanged.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.motion.kinematics import march
from armpa_opt.world.current import CurrentField

__all__ = ["TimedNetwork", "current_travel_times", "still_water_travel_times"]

EDGE_SAMPLES = 24
"""Sample points along an edge when marching it (the current is read at segment midpoints)."""


def still_water_travel_times(network: OperationNetwork, speed: float) -> np.ndarray:
    """The book's travel times ``d/|υ|`` per edge, ``(m,)``."""
    return np.asarray(network.lengths) / speed


def current_travel_times(
    network: OperationNetwork,
    current: CurrentField,
    t: float,
    speed: float,
    model: str = "crab",
    samples: int = EDGE_SAMPLES,
) -> np.ndarray:
    """Travel time of each straight edge through ``current`` leaving at time ``t``, ``(m,)``.

    Both directions are marched (the whole network in one call per direction)
    and averaged.
    """
    if network.n_edges == 0:
        return np.zeros(0)
    p = network.positions
    u, v = network.edges.T
    s = np.linspace(0.0, 1.0, samples)[None, :, None]
    forward = p[u][:, None] + s * (p[v] - p[u])[:, None]
    out = np.zeros(network.n_edges)
    for pts in (forward, forward[:, ::-1]):
        out += march(pts, current, t, speed, model).duration
    return 0.5 * out


class TimedNetwork(OperationNetwork):
    """An operation network whose edge times are given travel times plus task durations.

    Args:
        network: The network (positions, edges, tasks, S, D, T_nabla).
        travel: Travel time of each edge of ``network``, ``(m,)`` seconds.

    Raises:
        InputError: If ``travel`` does not have one finite positive time per edge.
    """

    def __init__(self, network: OperationNetwork, travel: np.ndarray) -> None:
        travel = np.asarray(travel, dtype=float)
        if travel.shape != (network.n_edges,) or not np.all(np.isfinite(travel)):
            raise InputError(f"travel: expected {network.n_edges} finite edge times")
        if np.any(travel <= 0):
            raise InputError("travel: every edge time must be > 0")
        travel = travel.copy()
        travel.setflags(write=False)
        self.travel = travel  # set first: the base constructor already reads the times
        super().__init__(
            network.positions,
            network.edges.tolist(),
            start=network.start,
            end=network.end,
            budget=network.budget,
            speed=network.speed,
            tasks=network.tasks,
            scores=network.scores,
            neutral_weight=network.neutral_weight,
            risk_floor=network.risk_floor,
        )

    @cached_property
    def times(self) -> np.ndarray:
        """Edge times t = travel + delta, ``(m,)``."""
        out = self.travel + self.durations
        out.setflags(write=False)
        return out
