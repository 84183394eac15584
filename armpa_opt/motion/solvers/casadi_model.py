"""Symbolic (CasADi) versions of the leg model for the NLP planner.

Everything here mirrors the numpy model of :mod:`armpa_opt.motion.kinematics`
and :mod:`armpa_opt.motion.cost` so the NLP optimises the same quantities the
metrics report:

* the sample points are a constant B-spline design matrix times the control
  points (6-9);
* the current of each snapshot is one CasADi function of a point, written
  once per field (uniform and shear exactly, the Lamb–Oseen vortex field
  (6-2) with linear interpolation between depth layers, its kinks at the
  inner layers rounded over :data:`DEPTH_ROUNDING` of the layer gap so the
  NLP stays twice differentiable there) and kept for every
  later leg and re-plan in that field, then mapped over the segment
  midpoints; a time-stepped vortex field's snapshots are blended by the
  arrival time of each segment with a smoothed step (width
  :data:`SWITCH_WIDTH` seconds) at each snapshot change, so the NLP sees the
  same forecast as the numpy cost (``current_mode="start"`` freezes the
  snapshot at the leg's start instead); any other steady field is tabulated on
  the window and read through a B-spline interpolant; a continuously varying
  field is a function of the point and the time (:func:`time_function`: the
  gridded field's own grid, or a table in space and time), read at each
  segment's mid-time as the numpy march reads it;
* the coast clearance is a CasADi interpolant of the map's distance field;
* obstacle centres and radii are functions of time (closed form for the
  static and constant-velocity tracks), evaluated at the arrival time of each
  sample.
"""

from __future__ import annotations

import math
import time
import weakref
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

DEPTH_ROUNDING = 0.1
"""Half-width of the rounding of the current's depth interpolation at each inner
layer, as a fraction of the smallest layer gap (the metrics interpolate linearly)."""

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


def _ramp(u, e: float):
    """``max(u, 0)`` with the corner rounded over ``|u| < e`` (C², exact elsewhere)."""
    s = u / e
    return ca.if_else(u <= -e, 0, ca.if_else(u >= e, u, e * (s + 1) ** 3 * (3 - s) / 16))


def _vortex_expr(field: VortexCurrent, k: int, x, y, z):
    layers = field.layers(int(k))
    d = [float(v) for v in layers.depths]
    vel = [
        _lamb_oseen(x, y, layers.centres[i], layers.circulation[i], layers.radius[i],
                    layers.gamma)
        for i in range(len(d))
    ]
    if len(d) == 1:
        return vel[0]
    # linear interpolation in depth, held beyond the outer layers, written as
    # c_0 + Σ slope_i · clamp(z - d_i, 0, d_{i+1} - d_i); the kinks at the inner
    # layers are rounded over ±DEPTH_ROUNDING (a fraction of the layer gap), so
    # the NLP's functions stay twice differentiable where a path crosses a layer
    zc = ca.fmin(ca.fmax(z, d[0]), d[-1])
    e = DEPTH_ROUNDING * min(b - a for a, b in zip(d[:-1], d[1:], strict=True))
    out = list(vel[0])
    for i in range(len(d) - 1):
        lo = zc - d[i] if i == 0 else _ramp(zc - d[i], e)
        hi = 0 if i == len(d) - 2 else _ramp(zc - d[i + 1], e)
        w = (lo - hi) / (d[i + 1] - d[i])
        for c in range(3):
            out[c] = out[c] + w * (vel[i + 1][c] - vel[i][c])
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


_FUNCTIONS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Per field, its snapshot functions by snapshot index (see :func:`snapshot_function`)."""


def snapshot_function(problem: LegProblem, k: int) -> ca.Function:
    """``current_k(p) -> (c, dc/dp)``: snapshot ``k``'s current and its 3×3 Jacobian at ``p``.

    The expression is written once per field and snapshot and kept for every
    later leg and re-plan in the same field (a field with a symbolic form
    depends on nothing but itself and ``k``); a tabulated field is built for
    the leg's window each time.
    """
    field = problem.current
    try:
        cached = _FUNCTIONS.setdefault(field, {})
    except TypeError:  # a field that cannot be weakly referenced or hashed
        cached = {}
    if k in cached:
        return cached[k]
    p = ca.SX.sym("p", 3)
    expr = snapshot_expr(field, k, p[0], p[1], p[2], problem)
    tabulated = expr is None
    if tabulated:
        expr = _tabulated_expr(problem, p[0], p[1], p[2], k)
    c = ca.vertcat(*expr)
    fn = ca.Function(f"current{k}", [p], [c, ca.jacobian(c, p)], ["p"], ["c", "dc"])
    # (a continuously varying field frozen at the leg's start depends on the leg)
    if not tabulated and field.time_variation is not TimeVariation.CONTINUOUS:
        cached[k] = fn
    return fn


# ---------------------------------------------------------------- continuous in time
CURRENT_INTERPOLANTS = ("bspline", "linear")
"""Interpolants of a gridded or tabulated current offered to the NLP."""

TABULATE_CELLS = 40
"""Points per horizontal axis of a continuously varying field tabulated for the NLP."""

TABULATE_STEP = 60.0
"""Seconds between the time levels of such a table."""


def _clamped(v, lo: float, hi: float):
    """``v`` held inside ``[lo, hi]`` (an interpolant's data range, as ``sample`` holds)."""
    return ca.fmin(ca.fmax(v, float(lo)), float(hi))


def grid_interpolant(name: str, axes: list[np.ndarray], values: np.ndarray, method: str):
    """``f(q) -> (u, v, w)``: a CasADi interpolant of ``values`` on a rectilinear grid.

    ``values`` has shape ``(len(axes[-1]), …, len(axes[0]), 3)`` (C order: the first
    axis varies fastest, as CasADi wants, the three components fastest of all). Axes
    with one point are dropped (the field is held along them); the query is held
    inside the grid. Returns a function of a point ``q`` with one entry per axis.
    """
    keep = [i for i, a in enumerate(axes) if len(a) >= 2]
    vals = np.asarray(values, dtype=float)
    drop = tuple(vals.ndim - 2 - i for i, a in enumerate(axes) if len(a) < 2)
    if drop:
        vals = vals.squeeze(axis=drop)
    grid = [np.asarray(axes[i], dtype=float) for i in keep]
    q = ca.SX.sym("q", len(axes))
    if not grid:  # one value everywhere
        c = ca.DM(vals.reshape(3))
        return ca.Function(name, [q], [c + 0 * q[0]])
    f = ca.interpolant(name, method, grid, vals.ravel(order="C"))
    arg = ca.vertcat(*[_clamped(q[i], axes[i][0], axes[i][-1]) for i in keep])
    return ca.Function(name, [q], [f(arg)])


@singledispatch
def time_function(field: CurrentField, problem: LegProblem, method: str = "bspline",
                  t_end: float | None = None) -> ca.Function:
    """``current(p, t) -> c``: a continuously time-varying field as a CasADi function.

    Fields register their own form (``@time_function.register``; the gridded ocean-
    model field registers an interpolant of its own grid); any other is tabulated on
    the leg's window at the leg's mean depth, every :data:`TABULATE_STEP` seconds from
    the start to ``t_end``, and read through an interpolant in ``(x, y, t)``.
    """
    xmin, xmax, ymin, ymax = problem.bounds
    n = TABULATE_CELLS
    t_end = problem.t0 + 3600.0 if t_end is None else float(t_end)
    nt = max(int(math.ceil((t_end - problem.t0) / TABULATE_STEP)) + 1, 2)
    xs, ys = np.linspace(xmin, xmax, n), np.linspace(ymin, ymax, n)
    ts = np.linspace(problem.t0, t_end, nt)
    zmid = 0.5 * (problem.start[2] + problem.goal[2])
    gt, gy, gx = np.meshgrid(ts, ys, xs, indexing="ij")
    pts = np.stack([gx, gy, np.full_like(gx, zmid)], -1)
    vals = field.sample(pts, gt)  # (nt, ny, nx, 3)
    f = grid_interpolant("current_xyt", [xs, ys, ts], vals, method)
    p, t = ca.SX.sym("p", 3), ca.SX.sym("t")
    return ca.Function("current_t", [p, t], [f(ca.vertcat(p[0], p[1], t))], ["p", "t"], ["c"])


def _gridded_interpolant(field, method: str, t_fixed: float | None = None):
    """``f([x; y; z; t]) -> (u, v, w)`` of a gridded field's own grid (edges held).

    With ``t_fixed`` the time axis is read at that time (a steady use of the field).
    """
    vals = np.stack([field.u, field.v, field.w], axis=-1)  # (nt, nz, ny, nx, 3)
    axes = [field.x, field.y, field.z, field.t]
    if method == "bspline" and any(1 < len(a) < 4 for a in axes):
        method = "linear"  # (CasADi's cubic B-spline needs four nodes per axis)
    if t_fixed is not None and len(field.t) > 1:
        tc = float(np.clip(t_fixed, field.t[0], field.t[-1]))
        i = int(np.clip(np.searchsorted(field.t, tc, side="right") - 1, 0, len(field.t) - 2))
        f = (tc - field.t[i]) / (field.t[i + 1] - field.t[i])
        vals = ((1.0 - f) * vals[i] + f * vals[i + 1])[None]
        axes[3] = np.array([tc])
    return grid_interpolant("gridded", axes, vals, method)


def _register_gridded() -> None:
    """Symbolic forms of the gridded field (and of a forecast on one): its own grid."""
    from armpa_opt.world.current import ForecastCurrent
    from armpa_opt.world.gridded import GriddedCurrent

    @time_function.register(GriddedCurrent)
    def _(field, problem, method="linear", t_end=None):
        f = _gridded_interpolant(field, method)
        p, t = ca.SX.sym("p", 3), ca.SX.sym("t")
        return ca.Function("current_t", [p, t], [f(ca.vertcat(p, t))], ["p", "t"], ["c"])

    @snapshot_expr.register(GriddedCurrent)
    def _(field, k, x, y, z, problem):
        f = _gridded_interpolant(field, "linear", problem.t0)
        c = f(ca.vertcat(x, y, z, problem.t0))
        return (c[0], c[1], c[2])

    def corrections(fc, p):
        """A forecast's bias and HADCP correction at ``p`` (SX), as ForecastCurrent's."""
        out = [fc.bias[i] + 0 * p[0] for i in range(3)]
        if len(fc.sites):
            w = [ca.exp(-0.5 * ca.sumsqr(p - ca.DM(s)) / fc.length_scale**2)
                 for s in np.asarray(fc.sites)]
            den = fc.prior + sum(w)
            for i in range(3):
                num = sum(wi * float(r[i]) for wi, r in zip(w, np.asarray(fc.residuals),
                                                             strict=True))
                out[i] = out[i] + num / den
        return out

    @time_function.register(ForecastCurrent)
    def _(field, problem, method="linear", t_end=None):
        p, t = ca.SX.sym("p", 3), ca.SX.sym("t")
        if isinstance(field.base, GriddedCurrent):
            c = _gridded_interpolant(field.base, method)(ca.vertcat(p, t))
        else:
            c = time_function(field.base, problem, method, t_end)(p, t)
        corr = corrections(field, p)
        return ca.Function("current_t", [p, t], [ca.vertcat(*[c[i] + corr[i] for i in range(3)])],
                           ["p", "t"], ["c"])


def is_continuous(problem: LegProblem, mode: str = "piecewise") -> bool:
    """Whether the NLP marches this leg's current in time (a continuously varying field)."""
    return problem.current.time_variation is TimeVariation.CONTINUOUS and mode != "start"


def snapshot_window(problem: LegProblem, t_end: float | None = None,
                    mode: str = "piecewise") -> tuple[list[int], list[float]]:
    """The snapshots in force over ``[t0, t_end]`` and the times they take over.

    A steady field has one snapshot; a piecewise-constant one
    (:class:`~armpa_opt.world.current.TimeVariation`) has one per snapshot in
    force during the leg (``mode="start"``: only the one at the start); a
    continuously varying field has one (the NLP marches it in time through
    :func:`time_function`, or freezes it at the start with ``mode="start"``).

    Returns:
        ``(ks, switches)``: snapshot indices, and ``switches[i]`` the time snapshot
        ``ks[i + 1]`` takes over (``len(switches) == len(ks) - 1``).
    """
    field = problem.current
    k0 = int(field.snapshot_index(problem.t0))
    k1 = k0
    if field.time_variation is TimeVariation.PIECEWISE and mode != "start" and t_end is not None:
        k1 = int(field.snapshot_index(t_end))
    return list(range(k0, k1 + 1)), [field.snapshot_start(k) for k in range(k0 + 1, k1 + 1)]


def current_at(problem: LegProblem, points, ks: list[int], first_order: bool = True) -> list:
    """The current of each snapshot in ``ks`` at the columns of ``points`` (MX ``3 × N``).

    Every snapshot function is mapped over the columns, so the graph holds one
    call per snapshot instead of an expression per point. With
    ``first_order`` the result is written as ``c(s) + dc(s)·(p − s)`` with
    ``s`` the points without derivatives: the same values and first
    derivatives, but the derivatives come from the 3×3 Jacobian at each point
    instead of a directional derivative of the vortex sum per decision
    variable (second derivatives of the current are then dropped, which
    suits a quasi-Newton Hessian).
    """
    n = points.shape[1]
    held = ca.stop_diff(points, 1) if first_order else points
    out = []
    for k in ks:
        fn = snapshot_function(problem, k).map(n)
        c, dc = fn(held)  # c: 3 × N, dc: 3 × 3N (one 3×3 block per point)
        if first_order:
            step = points - held  # zero, carries the derivative
            c = c + ca.vertcat(*[
                ca.sum1(ca.reshape(dc[i, :], 3, n) * step) for i in range(3)
            ])
        out.append(c)
    return out


def smooth_max(a, b, eps: float):
    """``max(a, b)`` smoothed over a width ``eps``: finite, with finite derivatives everywhere.

    Exceeds ``max(a, b)`` by at most ``eps/2`` (at ``a = b``) and by
    ``≈ eps²/(4|a − b|)`` away from it.
    """
    return 0.5 * (a + b + ca.sqrt((a - b) ** 2 + eps * eps))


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


def obstacle_centres(problem: LegProblem, horizon: float, times) -> list[tuple[object, object]]:
    """Per obstacle, its centre (``k × 3``) at each of ``times`` (``k × 1``), and the obstacle.

    A track of one or two samples (the static and the sensed constant-velocity
    obstacles) is written in closed form, exactly as
    :meth:`~armpa_opt.world.obstacles.Obstacle.centre_at` extends it; a longer
    track is tabulated from ``problem.t0`` to ``t0 + horizon`` and read through a
    linear interpolant (extrapolating linearly past the table).
    """
    out = []
    tgrid = problem.t0 + np.linspace(0.0, horizon, 64)
    for obs in problem.obstacles:
        ts, cs = np.asarray(obs.times, float), np.asarray(obs.centres, float)
        if len(ts) == 1:
            cen = ca.repmat(ca.DM(cs[0]).T, times.shape[0], 1)
        elif len(ts) == 2:
            vel = (cs[1] - cs[0]) / (ts[1] - ts[0])
            cen = ca.repmat(ca.DM(cs[0]).T, times.shape[0], 1) + ca.mtimes(
                times - ts[0], ca.DM(vel).T)
        else:
            cen_grid = np.asarray(obs.centre_at(tgrid))
            # multi-output interpolant: values ordered output-fastest per grid point
            f = ca.interpolant("obs", "linear", [tgrid], cen_grid.ravel(order="C"))
            cen = f(times.T).T
        out.append((cen, obs))
    return out


class DeadlineCallback(ca.Callback):
    """IPOPT iteration callback that asks IPOPT to stop once :attr:`deadline` has passed.

    IPOPT's own options are fixed when the solver is created; this callback
    lets one solver instance honour a different time limit on every call.
    :attr:`deadline` is a :func:`time.perf_counter` reading (``inf``: none);
    :attr:`fired` tells afterwards whether the stop came from here. An optional
    :attr:`monitor` sees every iterate (``monitor(x, f, g) -> bool``, numpy
    arrays and a float) and may stop the run too (:attr:`halted`).
    """

    def __init__(self, n_x: int, n_g: int):
        ca.Callback.__init__(self)
        self.n_x, self.n_g = int(n_x), int(n_g)
        self.deadline = math.inf
        self.fired = False
        self.monitor = None
        self.halted = False
        self.construct("deadline", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.n_x)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.n_g)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        # a non-zero return asks IPOPT to stop (it ends with User_Requested_Stop)
        if time.perf_counter() >= self.deadline:
            self.fired = True
            return [1]
        if self.monitor is not None and self.monitor(
                np.asarray(arg[0]).reshape(-1), float(arg[1]), np.asarray(arg[2]).reshape(-1)):
            self.halted = True
            return [1]
        return [0]


_register_gridded()
