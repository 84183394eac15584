"""Vectorised path cost (6-14) for a whole population of control-point sets.

``C_℘ = T_℘ (or L_℘) + T_ref · Σ_k Φ_k · violation_k`` where every violation
is a mean over the path's samples (segments), zero exactly when the
constraint holds everywhere:

========================  ========================================================
``depth``                 mean excess outside [depth_min, depth_max], m
``surge``                 mean excess of the surge speed over ``u_max``, m/s
``sway``                  mean excess of ``|v|`` (lateral current) over ``sway_max``, m/s
``yaw_rate``              mean excess of ``|ψ̇|`` over ``yaw_rate_max``, rad/s
``pitch``                 mean excess of the track pitch ``|θ|`` over ``pitch_max``, rad
``coast``                 mean shortfall of the coast clearance below the margin, m
``obstacle``              mean shortfall of the obstacle clearance (at the time each
                          sample is reached) below the margin, m
``ground_speed``          fraction of segments the vehicle cannot make good
========================  ========================================================

Shortfalls (rather than the book's 0/1 collision indicator) give the search
a slope out of land and obstacles; the reported ``collision_free`` flag is
the indicator itself (:mod:`armpa_opt.motion.metrics`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from armpa_opt.motion.kinematics import Kinematics, march
from armpa_opt.motion.penalty import VIOLATION_KINDS

if TYPE_CHECKING:
    from armpa_opt.motion.penalty import CostedLeg

@dataclass(frozen=True)
class Evaluation:
    """Cost breakdown of a population (every array has leading axis ``pop``).

    Attributes:
        points: Sample points ``(pop, m, 3)``.
        kin: Kinematic profiles.
        coast_clearance: Clearance to non-water cells per sample ``(pop, m)`` (+inf
            without a map).
        obstacle_clearance: Clearance to obstacle boundaries per sample ``(pop, m)``.
        violations: Violation measure per kind, each ``(pop,)``.
        base: ``T_℘`` or ``L_℘`` per path.
        cost: Total cost ``C_℘`` per path.
    """

    points: np.ndarray
    kin: Kinematics
    coast_clearance: np.ndarray
    obstacle_clearance: np.ndarray
    violations: dict[str, np.ndarray]
    base: np.ndarray
    cost: np.ndarray


def coast_clearance(problem: CostedLeg, points: np.ndarray) -> np.ndarray:
    """Signed distance of each point to the nearest non-water cell (+inf without a map)."""
    if problem.grid is None:
        return np.full(points.shape[:-1], np.inf)
    return problem.grid.clearance_at(points[..., :2])


def obstacle_clearance(problem: CostedLeg, points: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Signed distance to the nearest obstacle boundary at the times points are reached."""
    if len(problem.obstacles) == 0:
        return np.full(points.shape[:-1], np.inf)
    return problem.obstacles.clearance(points, times)


def evaluate_points(problem: CostedLeg, points: np.ndarray, *,
                    reference: bool = False) -> Evaluation:
    """Evaluate already sampled paths ``(pop, m, 3)`` (``reference``: numpy code only)."""
    v = problem.vehicle
    kin = march(points, problem.current, problem.t0, problem.speed, problem.kinematics,
                compiled=not reference)
    z = points[..., 2]
    clr_c = coast_clearance(problem, points)
    clr_o = obstacle_clearance(problem, points, kin.times)
    viol = {
        # (6-14) depth window Z_min <= Z <= Z_max
        "depth": np.mean(np.maximum(v.depth_min - z, 0) + np.maximum(z - v.depth_max, 0), 1),
        # (6-14) surge u <= u_max and sway |v| <= v_max
        "surge": np.mean(np.maximum(kin.surge - v.u_max, 0.0), axis=1),
        "sway": np.mean(np.maximum(np.abs(kin.sway) - v.sway_max, 0.0), axis=1),
        # (6-14) yaw rate |psi_dot| <= psi_dot_max
        "yaw_rate": (
            np.mean(np.maximum(np.abs(kin.yaw_rate) - v.yaw_rate_max, 0.0), axis=1)
            if kin.yaw_rate.shape[1]
            else np.zeros(len(points))
        ),
        # (6-14) collision with coast / uncertain cells and obstacle boundaries
        "coast": np.mean(np.maximum(problem.coast_margin - clr_c, 0.0), axis=1),
        "obstacle": np.mean(np.maximum(problem.obstacle_margin - clr_o, 0.0), axis=1),
        "ground_speed": np.mean(kin.infeasible, axis=1),
        # (7-1) pitch |theta| <= theta_max
        "pitch": np.mean(np.maximum(np.abs(kin.pitch) - v.pitch_max, 0.0), axis=1),
    }
    base = kin.duration if problem.objective == "time" else kin.length
    w = problem.weights.as_dict()
    penalty = sum(w[k] * viol[k] for k in VIOLATION_KINDS)
    # (6-14) C = T (or L) + sum of weighted violations
    cost = base + problem.reference * penalty
    cost = np.where(np.isfinite(cost), cost, np.inf)
    return Evaluation(points, kin, clr_c, clr_o, viol, base, cost)


def evaluate(problem: CostedLeg, X: np.ndarray, *, reference: bool = False) -> Evaluation:
    """Evaluate decision vectors ``X`` of shape ``(pop, 3n)`` (``reference``: numpy code only)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    return evaluate_points(problem, problem.sample(X), reference=reference)


def reference_cost(problem: CostedLeg, X: np.ndarray) -> np.ndarray:
    """Path cost (6-14) by the numpy reference march (what ``LegProblem.cost`` must equal)."""
    return evaluate(problem, X, reference=True).cost
