"""Paths and their metrics: length, time, violations, clearances, profiles (Fig 6.12).

A :class:`PlannedPath` is what every motion solver returns as its solution: the
decision vector, all control points, the sampled points and the time each
sample is reached. :func:`path_metrics` recomputes every reported number from
the path with the same cost code the optimisers use, and checks collisions
on a denser resampling so thin land features between samples are not missed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpa_opt.motion.cost import Evaluation, evaluate, evaluate_points
from armpa_opt.motion.penalty import VIOLATION_KINDS
from armpa_opt.motion.problem import LegProblem
from armpa_opt.motion.spline import SplineBasis

KINEMATIC_TOL = 1e-6
"""Violation measures at or below this count as satisfied."""


@dataclass(frozen=True, eq=False)
class PlannedPath:
    """A planned leg path.

    Attributes:
        x: Decision vector (free control points, ``(3n,)``).
        control: All control points including the fixed ends ``(n + 2, 3)``.
        points: Sample points ``(m, 3)``.
        times: Time each sample is reached ``(m,)`` (absolute seconds).
    """

    x: np.ndarray
    control: np.ndarray
    points: np.ndarray
    times: np.ndarray

    @property
    def duration(self) -> float:
        """Travel time ``T_℘`` (s)."""
        return float(self.times[-1] - self.times[0])

    @property
    def length(self) -> float:
        """PlannedPath length ``L_℘`` (m)."""
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())

    def to_dict(self) -> dict[str, list]:
        """JSON-friendly form."""
        return {
            "control_points": self.control.tolist(),
            "points": self.points.tolist(),
            "times": self.times.tolist(),
        }


def own_problem(problem: LegProblem, x: np.ndarray | PlannedPath) -> LegProblem:
    """The leg problem a path was planned in: ``problem``, or it with the path's own spline.

    Most solvers plan in the problem's spline (``n`` free control points, ``m``
    samples). A path with more control points or samples (the reachability
    reference follows routes the leg's spline cannot) is evaluated with a basis of
    its own size and the problem's degree, so every metric reads it unchanged.
    """
    if not isinstance(x, PlannedPath):
        return problem
    n_free, m = x.x.size // 3, len(x.points)
    if n_free == problem.basis.n_free and m == problem.basis.samples:
        return problem
    basis = SplineBasis(n_free=n_free, degree=problem.basis.degree, samples=m)
    return problem.replace(basis=basis)


def make_path(problem: LegProblem, x: np.ndarray) -> PlannedPath:
    """Build the :class:`PlannedPath` of decision vector ``x`` in ``problem``."""
    x = np.asarray(x, dtype=float).reshape(-1)
    ev = evaluate(problem, x[None])
    control = problem.basis.full_control(x.reshape(-1, 3), problem.start, problem.goal)
    return PlannedPath(x=x.copy(), control=control, points=ev.points[0], times=ev.kin.times[0])


def dense_evaluation(
    problem: LegProblem, x: np.ndarray, spacing: float | None = None
) -> Evaluation:
    """Evaluate ``x`` on a resampling with about ``spacing`` metres between samples.

    The default spacing is half a map cell (5 m without a map).
    """
    x = np.asarray(x, dtype=float).reshape(1, -1)
    pts = problem.sample(x)
    length = float(np.linalg.norm(np.diff(pts[0], axis=0), axis=1).sum())
    if spacing is None:
        spacing = 0.5 * problem.grid.resolution if problem.grid is not None else 5.0
    m = int(np.clip(np.ceil(length / spacing) + 1, problem.basis.samples, 20_000))
    basis = SplineBasis(n_free=problem.basis.n_free, degree=problem.basis.degree, samples=m)
    return evaluate_points(problem, basis.sample(x, problem.start, problem.goal))


def path_metrics(problem: LegProblem, x: np.ndarray | PlannedPath) -> dict[str, float | bool]:
    """Every reported scalar of a path.

    Keys: ``path_time``, ``length``, ``cost``, ``violation_<kind>`` for each kind of
    :data:`VIOLATION_KINDS`, ``collision_free``, ``feasible``, ``min_clearance_coast``,
    ``min_clearance_obstacles``, ``max_surge``, ``max_abs_sway``, ``max_abs_yaw_rate``.
    Time, length, cost and violations use the problem's samples (what the
    optimisers saw); collisions and clearances use a dense resampling.
    """
    problem = own_problem(problem, x)
    xv = x.x if isinstance(x, PlannedPath) else np.asarray(x, dtype=float).reshape(-1)
    ev = evaluate(problem, xv[None])
    dense = dense_evaluation(problem, xv)
    min_coast = float(dense.coast_clearance.min())
    min_obs = float(dense.obstacle_clearance.min())
    collision_free = bool(min_coast >= 0.0 and min_obs >= 0.0)
    out: dict[str, float | bool] = {
        "path_time": float(ev.kin.duration[0]),
        "length": float(ev.kin.length[0]),
        "cost": float(ev.cost[0]),
    }
    for k in VIOLATION_KINDS:
        out[f"violation_{k}"] = float(ev.violations[k][0])
    kinematic_ok = all(
        out[f"violation_{k}"] <= KINEMATIC_TOL
        for k in ("depth", "surge", "sway", "yaw_rate", "ground_speed", "pitch")
    )
    out.update(
        collision_free=collision_free,
        feasible=bool(collision_free and kinematic_ok),
        min_clearance_coast=min_coast,
        min_clearance_obstacles=min_obs,
        max_surge=float(ev.kin.surge[0].max()),
        max_abs_sway=float(np.abs(ev.kin.sway[0]).max()),
        max_abs_yaw_rate=float(np.abs(ev.kin.yaw_rate[0]).max()) if ev.kin.yaw_rate.size else 0.0,
    )
    return out


def violations_of(metrics: dict) -> dict[str, float]:
    """The ``violation_<kind>`` entries of a metrics dict, keyed by kind."""
    return {k: float(metrics[f"violation_{k}"]) for k in VIOLATION_KINDS}


def profiles(problem: LegProblem, x: np.ndarray | PlannedPath) -> dict[str, np.ndarray]:
    """Surge, sway and yaw-rate profiles along a path (book Fig 6.12).

    Returns:
        Arrays keyed ``s`` (arc length at segment midpoints), ``t`` (time at
        segment starts), ``surge``, ``sway``, ``ground_speed``, ``heading``,
        ``pitch`` (per segment) and ``yaw_rate`` (per interior sample, aligned
        with ``s[1:]``), plus the limits ``u_max``, ``sway_max``, ``yaw_rate_max``.
    """
    problem = own_problem(problem, x)
    xv = x.x if isinstance(x, PlannedPath) else np.asarray(x, dtype=float).reshape(-1)
    kin = evaluate(problem, xv[None]).kin
    s_nodes = np.r_[0.0, np.cumsum(kin.ds[0])]
    v = problem.vehicle
    return {
        "s": 0.5 * (s_nodes[1:] + s_nodes[:-1]),
        "t": kin.times[0, :-1],
        "surge": kin.surge[0],
        "sway": kin.sway[0],
        "ground_speed": kin.ground_speed[0],
        "heading": kin.heading[0],
        "pitch": kin.pitch[0],
        "yaw_rate": kin.yaw_rate[0],
        "u_max": np.array(v.u_max),
        "sway_max": np.array(v.sway_max),
        "yaw_rate_max": np.array(v.yaw_rate_max),
    }
