"""Fused compiled path cost (6-10 … 6-14) for a population (private).

One pass per path does what :func:`armpa_opt.motion.cost.evaluate_points` does
with whole-array numpy operations: the travel-time march (the current read at
each segment midpoint in the snapshot in force when the segment is entered),
the kinematic profiles, the map and obstacle clearances at the time each
sample is reached, the violation means and the weighted cost. The numpy code
stays the reference; the results agree to rounding (the tests hold them to
1e-9 relative).

A leg's constant tables (vortex parameters, padded obstacle tracks, the map
window's clearance field) are built once per :class:`LegProblem` and kept
while the problem lives.
"""

from __future__ import annotations

import math
import weakref
from typing import TYPE_CHECKING

import numpy as np

from armpa_opt.motion.kinematics import MIN_GROUND_FRACTION
from armpa_opt.world import _kernels as K
from armpa_opt.world.current import NoCurrent, TimeVariation, VortexCurrent

if TYPE_CHECKING:
    from armpa_opt.motion.problem import LegProblem

_STEADY, _VORTEX, _STILL = 0, 1, 2
_NO_CPRE = np.zeros((1, 1, 3))
_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_EMPTY_OBS = K.obstacle_tables(())
_NO_GRID = (np.zeros((1, 1)), 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
_NO_VORTEX = (np.zeros(1), np.zeros((1, 1, 1)), np.zeros((1, 1, 1)), np.zeros((1, 1, 1)),
              np.ones((1, 1, 1)), np.zeros((1, 1, 1)), 1.0)


def supported(problem: LegProblem) -> bool:
    """Whether the compiled cost handles this problem's current field."""
    cur = problem.current
    return K.enabled() and (
        cur.time_variation is TimeVariation.STEADY or type(cur) is VortexCurrent
    )


def _tables(problem: LegProblem) -> tuple:
    tab = _TABLES.get(problem)
    if tab is None:
        cur = problem.current
        mode = (_VORTEX if type(cur) is VortexCurrent
                else _STILL if type(cur) is NoCurrent else _STEADY)
        vortex = K.cached_vortex_tables(cur) if mode == _VORTEX else _NO_VORTEX
        obs = (K.cached_obstacle_tables(problem.obstacles) if len(problem.obstacles)
               else _EMPTY_OBS)
        grid = K.grid_tables(problem.grid) if problem.grid is not None else _NO_GRID
        v = problem.vehicle
        w = problem.weights.as_dict()
        from armpa_opt.motion.cost import VIOLATION_KINDS

        limits = np.array([v.depth_min, v.depth_max, v.u_max, v.sway_max, v.yaw_rate_max,
                           problem.coast_margin, problem.obstacle_margin, v.pitch_max],
                          dtype=float)
        weights = np.array([w[k] for k in VIOLATION_KINDS], dtype=float)
        tab = (mode, vortex, obs, problem.grid is not None, grid, limits, weights)
        _TABLES[problem] = tab
    return tab


def path_costs(problem: LegProblem, X: np.ndarray) -> np.ndarray:
    """Cost (6-14) of decision vectors ``(pop, 3n)`` with the compiled kernel."""
    X = np.ascontiguousarray(X, dtype=float)
    mode, vortex, obs, has_grid, grid, limits, weights = _tables(problem)
    if mode == _STEADY:
        pts = problem.sample(X)
        mid = 0.5 * (pts[:, 1:] + pts[:, :-1])
        cpre = np.ascontiguousarray(problem.current.velocity(mid, problem.t0), dtype=float)
    else:
        cpre = _NO_CPRE
    basis = problem.basis
    return _cost_kernel(
        X, basis.matrix, problem.start, problem.goal, float(problem.t0), float(problem.speed),
        problem.kinematics == "crab",
        MIN_GROUND_FRACTION * problem.speed, mode, cpre, *vortex, *obs, has_grid, *grid,
        limits, weights, float(problem.reference), problem.objective == "time",
    )


@K.jit
def sample_path(x, basis, start, goal, out):
    """(6-9) sample points ``(m, 3)`` of one decision vector (the spline's sparse rows)."""
    m = basis.shape[0]
    n_free = basis.shape[1] - 2
    for k in range(m):
        for c in range(3):
            acc = 0.0
            for j in range(n_free):  # zero entries add exactly ±0
                acc += basis[k, j + 1] * x[3 * j + c]
            acc += basis[k, 0] * start[c]
            acc += basis[k, n_free + 1] * goal[c]
            out[k, c] = acc
    for c in range(3):
        out[0, c] = start[c]
        out[m - 1, c] = goal[c]


@K.jit
def _ground_speed(cu, cv, cw, tx, ty, tz, speed, crab, floor):
    """(6-11, 6-12) surge, ground speed and feasibility of the crab or book model."""
    along = cu * tx + cv * ty + cw * tz
    cross2 = max(cu * cu + cv * cv + cw * cw - along * along, 0.0)
    if crab:
        disc = speed * speed - cross2
        surge = math.sqrt(max(disc, 0.0))
        vg = along + surge
        return surge, vg, disc > 0.0 and vg > floor
    vg = speed + along
    return speed, vg, vg > floor


@K.jit
def _yaw_violation(heading, dt, m, yaw_max):
    """(6-10) summed excess of the yaw rate at the interior samples."""
    v_yaw = 0.0
    for k in range(m - 2):
        # heading change wrapped to (-π, π] (numpy: angle(exp(i·Δψ)))
        dpsi = heading[k + 1] - heading[k]
        if dpsi > math.pi:
            dpsi -= 2.0 * math.pi
        elif dpsi <= -math.pi:
            dpsi += 2.0 * math.pi
        node = max(0.5 * (dt[k + 1] + dt[k]), 1e-9)
        v_yaw += max(abs(dpsi / node) - yaw_max, 0.0)
    return v_yaw


@K.jit
def _coast_excess(x, y, has_grid, clr, ox, oy, res, xmin, xmax, ymin, ymax, margin):
    """Shortfall of the coast clearance from its margin at one sample (0 without a map)."""
    if not has_grid:
        return 0.0
    c_clr = K.grid_clearance_point(x, y, clr, ox, oy, res, xmin, xmax, ymin, ymax)
    return max(margin - c_clr, 0.0)


@K.jit
def _obstacle_excess(x, y, z, t, n_times, o_times, o_centres, o_radius, o_growth, o_t0,
                     margin):
    """Shortfall of the obstacle clearance at time ``t`` from its margin (0 without any)."""
    if n_times.shape[0] == 0:
        return 0.0
    o_clr = K.obstacle_clearance_point(x, y, z, t, n_times, o_times, o_centres, o_radius,
                                       o_growth, o_t0)
    return max(margin - o_clr, 0.0)


@K.jit
def _cost_kernel(X, basis, start, goal, t0, speed, crab, floor, mode, cpre,
                 depths, cx, cy, g2pi, inv_ell2, wfac, period,
                 n_times, o_times, o_centres, o_radius, o_growth, o_t0,
                 has_grid, clr, ox, oy, res, xmin, xmax, ymin, ymax,
                 limits, weights, reference, objective_time):
    pop = X.shape[0]
    m = basis.shape[0]
    pts = np.empty((1, m, 3))
    n_snap = cx.shape[0]
    depth_min, depth_max, u_max, sway_max, yaw_max = (limits[0], limits[1], limits[2],
                                                      limits[3], limits[4])
    coast_margin, obstacle_margin, pitch_max = limits[5], limits[6], limits[7]
    out = np.empty(pop)
    heading = np.empty(m - 1)
    dt = np.empty(m - 1)
    for q in range(pop):
        sample_path(X[q], basis, start, goal, pts[0])
        p, cum, t_k, length = 0, 0.0, t0, 0.0
        v_surge = v_sway = v_ground = v_depth = v_coast = v_obs = v_pitch = 0.0
        for k in range(m):
            x, y, z = pts[p, k, 0], pts[p, k, 1], pts[p, k, 2]
            # (6-14) depth window, coast and obstacle clearance of sample k at time t_k
            v_depth += max(depth_min - z, 0.0) + max(z - depth_max, 0.0)
            v_coast += _coast_excess(x, y, has_grid, clr, ox, oy, res, xmin, xmax, ymin, ymax,
                                     coast_margin)
            v_obs += _obstacle_excess(x, y, z, t_k, n_times, o_times, o_centres, o_radius,
                                      o_growth, o_t0, obstacle_margin)
            if k == m - 1:
                break
            dx = pts[p, k + 1, 0] - x
            dy = pts[p, k + 1, 1] - y
            dz = pts[p, k + 1, 2] - z
            ds = math.sqrt(dx * dx + dy * dy + dz * dz)
            inv = max(ds, 1e-12)
            tx, ty, tz = dx / inv, dy / inv, dz / inv
            if mode == 1:
                # snapshot in force when the segment is entered, field at its midpoint
                ks = min(max(math.floor(t_k / period), 0.0), n_snap - 1.0)
                cu, cv, cw = K.vortex_point(
                    0.5 * (pts[p, k + 1, 0] + x), 0.5 * (pts[p, k + 1, 1] + y),
                    0.5 * (pts[p, k + 1, 2] + z), int(ks), depths, cx, cy, g2pi, inv_ell2,
                    wfac)
            elif mode == 2:
                cu, cv, cw = 0.0, 0.0, 0.0
            else:
                cu, cv, cw = cpre[q, k, 0], cpre[q, k, 1], cpre[q, k, 2]
            surge, vg, ok = _ground_speed(cu, cv, cw, tx, ty, tz, speed, crab, floor)
            step = max(vg, floor) if ok else floor
            # (6-13) t_{k+1} = t_k + ds / v_g
            cum += ds / step
            t_next = t0 + cum
            dt[k] = t_next - t_k
            t_k = t_next
            length += ds
            v_surge += max(surge - u_max, 0.0)
            hh = max(math.sqrt(tx * tx + ty * ty), 1e-12)
            sway = cu * (-ty / hh) + cv * (tx / hh)
            v_sway += max(abs(sway) - sway_max, 0.0)
            if not ok:
                v_ground += 1.0
            # (7-1) track pitch |theta| <= theta_max
            pitch = math.atan2(-dz, math.sqrt(dx * dx + dy * dy))
            v_pitch += max(abs(pitch) - pitch_max, 0.0)
            heading[k] = math.atan2(dy, dx)
        v_yaw = _yaw_violation(heading, dt, m, yaw_max)
        nseg = m - 1.0
        viol3 = v_yaw / (m - 2.0) if m > 2 else 0.0
        penalty = (0.0 + weights[0] * (v_depth / m) + weights[1] * (v_surge / nseg)
                   + weights[2] * (v_sway / nseg) + weights[3] * viol3
                   + weights[4] * (v_coast / m) + weights[5] * (v_obs / m)
                   + weights[6] * (v_ground / nseg) + weights[7] * (v_pitch / nseg))
        base = (t_k - t0) if objective_time else length
        c = base + reference * penalty
        out[q] = c if math.isfinite(c) else np.inf
    return out
