"""Symbolic (CasADi) versions of the leg model for the NLP planner.

Everything here mirrors the numpy model of :mod:`armpa_opt.motion.kinematics`
and :mod:`armpa_opt.motion.cost` so the NLP optimises the same quantities the
metrics report:

* the sample points are a constant B-spline design matrix times the control
  points (6-9);
* the current is written as an expression: uniform and shear fields exactly,
  the Lamb–Oseen vortex field (6-2) with linear interpolation between depth
  layers; a time-stepped vortex field is written per snapshot and blended by
  the arrival time of each segment with a smoothed step (width
  :data:`SWITCH_WIDTH` seconds) at each snapshot change, so the NLP sees the
  same forecast as the numpy cost (``current_mode="start"`` freezes the
  snapshot at the leg's start instead); any other field is tabulated on the
  window at the start time and read through a B-spline interpolant;
* the coast clearance is a CasADi interpolant of the map's distance field;
* obstacle centres and radii are interpolants over time, evaluated at the
  arrival time of each sample.
"""

from __future__ import annotations

from functools import singledispatch

import casadi as ca
import numpy as np

from armpa_opt.motion.problem import LegProblem
from armpa_opt.world.current import (
    CurrentField,
    NoCurrent,
    ShearCurrent,
    TimeVariation,
    UniformCurrent,
    VortexCurrent,
)

SWITCH_WIDTH = 10.0
"""Time scale (s) of the smoothed switch between current snapshots."""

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


def _vortex_expr(field: VortexCurrent, k: int, x, y, z):
    layers = field.layers(int(k))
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


def _tabulated_expr(problem: LegProblem, x, y, z, k: int = 0, n: int = 60):
    xmin, xmax, ymin, ymax = problem.bounds
    xs, ys = np.linspace(xmin, xmax, n), np.linspace(ymin, ymax, n)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    zmid = 0.5 * (problem.start[2] + problem.goal[2])
    pts = np.stack([gx, gy, np.full_like(gx, zmid)], -1)
    field = problem.current
    t = max(problem.t0, field.snapshot_start(k)) if k else problem.t0
    vel = field.velocity(pts, t)
    comps = []
    for c in range(3):
        f = ca.interpolant(f"cur{c}", "bspline", [xs, ys], vel[..., c].ravel(order="F"))
        comps.append(f(ca.vertcat(x, y)))
    return tuple(comps)


@singledispatch
def snapshot_expr(field: CurrentField, k: int, x, y, z, problem: LegProblem) -> tuple | None:
    """The current of snapshot ``k`` as CasADi expressions, or ``None`` to tabulate it.

    Fields register their own symbolic form (``@snapshot_expr.register``); one
    without gets tabulated on the leg's window and read through an interpolant.
    """
    return None


@snapshot_expr.register
def _(field: NoCurrent, k, x, y, z, problem):
    return (0 * x, 0 * x, 0 * x)


@snapshot_expr.register
def _(field: UniformCurrent, k, x, y, z, problem):
    return (0 * x + field.u, 0 * x + field.v, 0 * x + field.w)


@snapshot_expr.register
def _(field: ShearCurrent, k, x, y, z, problem):
    return (field.k * (y - field.y0), 0 * x, 0 * x)


@snapshot_expr.register
def _(field: VortexCurrent, k, x, y, z, problem):
    return _vortex_expr(field, k, x, y, z)


def current_snapshots(problem: LegProblem, x, y, z, t_end: float | None = None,
                      mode: str = "piecewise") -> tuple[list[tuple], list[float]]:
    """Current expressions per time snapshot over ``[t0, t_end]`` and the switch times.

    A steady field has one snapshot; a piecewise-constant one
    (:class:`~armpa_opt.world.current.TimeVariation`) has one per snapshot in
    force during the leg (``mode="start"``: only the one at the start); a
    continuously varying field is frozen at the start time.

    Returns:
        ``(fields, switches)``: ``fields[i]`` is ``(u, v, w)`` at the symbolic points
        for the ``i``-th snapshot in force, ``switches[i]`` the time snapshot
        ``i + 1`` takes over (``len(switches) == len(fields) - 1``).
    """
    field = problem.current
    k0 = int(field.snapshot_index(problem.t0))
    k1 = k0
    if field.time_variation is TimeVariation.PIECEWISE and mode != "start" and t_end is not None:
        k1 = int(field.snapshot_index(t_end))
    fields = []
    for k in range(k0, k1 + 1):
        expr = snapshot_expr(field, k, x, y, z, problem)
        fields.append(expr if expr is not None else _tabulated_expr(problem, x, y, z, k))
    switches = [field.snapshot_start(k) for k in range(k0 + 1, k1 + 1)]
    return fields, switches


def blend(fields: list[tuple], switches: list[float], t, i: int | None = None) -> tuple:
    """The current in force at time ``t``: snapshots joined by smoothed steps.

    ``i`` selects one row of column-vector fields (``None``: use them whole).
    """
    def pick(e):
        return e if i is None else e[i]

    out = [pick(c) for c in fields[0]]
    for s, prev, nxt in zip(switches, fields[:-1], fields[1:], strict=True):
        step = 0.5 * (1 + ca.tanh((t - s) / SWITCH_WIDTH))
        out = [o + step * (pick(b) - pick(a)) for o, a, b in zip(out, prev, nxt, strict=True)]
    return tuple(out)


def clearance_function(problem: LegProblem, method: str = "bspline") -> ca.Function | None:
    """Interpolant ``clr([x; y])`` of the window's coast clearance (``None`` without a map)."""
    grid = problem.grid
    if grid is None:
        return None
    clr = np.asarray(grid.clearance)
    xs, ys = grid.x_centres, grid.y_centres
    # "linear" on the full grid is exactly the bilinear field the numpy cost reads;
    # "bspline" is smoother but subsampled to keep its construction cheap
    stride = 1 if method == "linear" else max(
        int(np.ceil(max(len(xs), len(ys)) / MAX_INTERP_CELLS)), 1
    )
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
