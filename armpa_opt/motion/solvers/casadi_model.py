"""Symbolic (CasADi) versions of the leg model for the NLP planner.

Everything here mirrors the numpy model of :mod:`armpa_opt.motion.kinematics`
and :mod:`armpa_opt.motion.cost` so the NLP optimises the same quantities the
metrics report:

* the sample points are a constant B-spline design matrix times the control
  points (6-9);
* the current is written as an expression: uniform and shear fields exactly,
  the Lamb–Oseen vortex field (6-2) with linear interpolation between depth
  layers, **frozen at the snapshot in force at the leg's start time** (a
  time-stepped field is handled by re-planning when it steps, as in 6.2.2);
  any other field is tabulated on the window at the start time and read
  through a B-spline interpolant;
* the coast clearance is a CasADi interpolant of the map's distance field;
* obstacle centres and radii are interpolants over time, evaluated at the
  arrival time of each sample.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from armpa_opt.motion.problem import LegProblem
from armpa_opt.world.current import NoCurrent, ShearCurrent, UniformCurrent, VortexCurrent

MAX_INTERP_CELLS = 180
"""Largest interpolant grid side; finer maps are subsampled for the NLP."""


def _lamb_oseen(x, y, centres, circulation, radius, gamma):
    """(6-2) Lamb–Oseen superposition of one layer as CasADi expressions."""
    u = v = w = 0
    for j in range(len(circulation)):
        dx = x - float(centres[j][0])
        dy = y - float(centres[j][1])
        r2 = dx * dx + dy * dy + 1e-9
        ell2 = float(radius[j]) ** 2
        g = float(circulation[j])
        f = (1 - ca.exp(-r2 / ell2)) * (g / (2 * np.pi)) / r2
        u = u - dy * f
        v = v + dx * f
        if gamma:
            w = w + gamma * g / (2 * np.pi * np.sqrt(ell2)) * ca.exp(-r2 / (2 * ell2))
    return u, v, w


def _vortex_expr(field: VortexCurrent, t0: float, x, y, z):
    layers = field.layers(int(field.snapshot_index(t0)))
    d = layers.depths
    vel = [
        _lamb_oseen(x, y, layers.centres[i], layers.circulation[i], layers.radius[i],
                    layers.gamma)
        for i in range(len(d))
    ]
    if len(d) == 1:
        return vel[0]
    zc = ca.fmin(ca.fmax(z, float(d[0])), float(d[-1]))
    out = [0, 0, 0]
    for i in range(len(d)):
        # hat weight of layer i for linear interpolation in depth
        wt = 0
        if i > 0:
            wt = wt + ca.if_else(
                ca.logic_and(zc >= d[i - 1], zc <= d[i]), (zc - d[i - 1]) / (d[i] - d[i - 1]), 0
            )
        if i < len(d) - 1:
            wt = wt + ca.if_else(
                ca.logic_and(zc > d[i], zc < d[i + 1]), (d[i + 1] - zc) / (d[i + 1] - d[i]), 0
            )
            if i == 0:
                wt = wt + ca.if_else(zc <= d[0], 1, 0)
        for c in range(3):
            out[c] = out[c] + wt * vel[i][c]
    return tuple(out)


def _tabulated_expr(problem: LegProblem, x, y, z, n: int = 60):
    xmin, xmax, ymin, ymax = problem.bounds
    xs, ys = np.linspace(xmin, xmax, n), np.linspace(ymin, ymax, n)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    zmid = 0.5 * (problem.start[2] + problem.goal[2])
    pts = np.stack([gx, gy, np.full_like(gx, zmid)], -1)
    vel = problem.current.velocity(pts, problem.t0)
    comps = []
    for c in range(3):
        f = ca.interpolant(f"cur{c}", "bspline", [xs, ys], vel[..., c].ravel(order="F"))
        comps.append(f(ca.vertcat(x, y)))
    return tuple(comps)


def current_expr(problem: LegProblem, x, y, z):
    """Current ``(u, v, w)`` at symbolic points, as in force at ``problem.t0``."""
    field = problem.current
    if isinstance(field, NoCurrent):
        return 0 * x, 0 * x, 0 * x
    if isinstance(field, UniformCurrent):
        return 0 * x + field.u, 0 * x + field.v, 0 * x + field.w
    if isinstance(field, ShearCurrent):
        return field.k * (y - field.y0), 0 * x, 0 * x
    if isinstance(field, VortexCurrent):
        return _vortex_expr(field, problem.t0, x, y, z)
    return _tabulated_expr(problem, x, y, z)


def clearance_function(problem: LegProblem, method: str = "bspline") -> ca.Function | None:
    """Interpolant ``clr([x; y])`` of the window's coast clearance (``None`` without a map)."""
    grid = problem.grid
    if grid is None:
        return None
    clr = np.asarray(grid.clearance)
    xs, ys = grid.x_centres, grid.y_centres
    stride = max(int(np.ceil(max(len(xs), len(ys)) / MAX_INTERP_CELLS)), 1)
    if stride > 1:
        xs, ys, clr = xs[::stride], ys[::stride], clr[::stride, ::stride]
    if len(xs) < 2 or len(ys) < 2:
        return None
    # CasADi wants the first grid axis varying fastest: values[x_i, y_j] column-major
    return ca.interpolant("clr", method, [xs, ys], clr.T.ravel(order="F"))


def obstacle_functions(problem: LegProblem, horizon: float) -> list[tuple[ca.Function, object]]:
    """Per obstacle, an interpolant ``t → centre(t)`` and the obstacle itself.

    The centre track is tabulated from ``problem.t0`` to ``t0 + horizon`` (linear
    interpolation, which is exact for the sensed constant-velocity tracks).
    """
    out = []
    tgrid = problem.t0 + np.linspace(0.0, horizon, 64)
    for obs in problem.obstacles:
        cen = np.asarray(obs.centre_at(tgrid))
        # multi-output interpolant: values ordered output-fastest per grid point;
        # CasADi's linear interpolant extrapolates linearly past the grid
        f = ca.interpolant("obs", "linear", [tgrid], cen.ravel(order="C"))
        out.append((f, obs))
    return out
