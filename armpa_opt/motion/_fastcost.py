"""Fused compiled path cost (6-10 … 6-14) for a population (private).

One pass per path does what :func:`armpa_opt.motion.cost.evaluate_points` does
with whole-array numpy operations: the travel-time march (the current read at
each segment midpoint in the snapshot in force when the segment is entered; a
segment that a snapshot change falls inside is cut there and each piece flown
in its own snapshot),
the kinematic profiles, the map and obstacle clearances at the time each
sample is reached, the violation means and the weighted cost. The numpy code
stays the reference; the results agree to rounding (the tests hold them to
1e-9 relative).

A leg's constant tables (vortex parameters, padded obstacle tracks and their
slopes, the map window's clearance field) are built once per
:class:`~armpa_opt.motion.problem.LegProblem` and kept while the problem lives.
The compiled march of a vortex field, shared with the kinematics' march, is
:mod:`armpa_opt.motion._marchkernel`.

Where the time goes and how it is kept small (each step gives the values of
the straightforward loop, so the results do not depend on it):

* the vortex field is evaluated for runs of consecutive segments that share
  the snapshot and the depth layers, with SIMD code over the run's midpoints
  (:func:`armpa_opt.world._kernels.vortex_layer_add`); the run ends where the
  march is predicted to enter the next snapshot, and a segment entered in
  another snapshot than predicted starts a new run from itself;
* what does not depend on the march (tangents, normals, midpoints, pitch) is
  computed in a pass of its own before it, the clearances after it, when the
  time of every sample is known;
* the arctangents of the pitch and yaw-rate terms are only taken where a
  bound without them cannot show that the excess is exactly zero.
"""

from __future__ import annotations

import math
import weakref
from typing import TYPE_CHECKING

import numpy as np

from armpa_opt.core.threads import run_chunks
from armpa_opt.motion._marchkernel import _ground_speed, split_segment
from armpa_opt.motion.kinematics import MIN_GROUND_FRACTION
from armpa_opt.motion.penalty import VIOLATION_KINDS
from armpa_opt.world import _gridkernel
from armpa_opt.world import _kernels as K
from armpa_opt.world import _vortextable as VT
from armpa_opt.world.current import ForecastCurrent, NoCurrent, TimeVariation, VortexCurrent

if TYPE_CHECKING:
    from armpa_opt.motion.penalty import CostedLeg

_STEADY, _VORTEX, _STILL, _FORECAST, _GRIDDED = 0, 1, 2, 3, 4
_NO_CPRE = K.frozen(np.zeros((1, 1, 3)))
_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_EMPTY_OBS = K.obstacle_tables(())
_inline = K.jit(inline="always")  # helpers compiled into the kernel (no reference counting)
_RUN = 32  # most segments whose field is evaluated in one run
_RUN_MARGIN = 1  # segments a run goes on past the predicted snapshot change
# (every array read-only: see K.frozen)
_NO_GRID = (K.frozen(np.zeros((1, 1))), 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0)
_NO_VORTEX = (*(K.frozen(np.zeros(shape)) for shape in (1, (1, 1, 1), (1, 1, 1), (1, 1, 1))),
              K.frozen(np.ones((1, 1, 1))), K.frozen(np.zeros((1, 1, 1))), 1.0)
_BAKED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_BAKED_PER_FIELD = 4  # tables kept per field (each leg window one)
_NO_FORECAST = (K.frozen(np.zeros(3)), K.frozen(np.zeros((0, 3))), K.frozen(np.zeros((0, 3))),
                1.0, 1.0)
_NO_GRIDDED = (*(K.frozen(np.zeros(1)) for _ in range(4)),
               *(K.frozen(np.zeros((1, 1, 1, 1))) for _ in range(3)), math.nan)
MID_TIME_TOL = 1e-12
"""Relative change of a segment's time at which its mid-time fixed point has converged."""
MID_TIME_ITER = 50
"""Most fixed-point steps per segment (each contracts by about ``dt·|∂c/∂t|/|υ|``)."""


def _is_forecast(cur) -> bool:
    """A forecast whose pattern is a vortex snapshot (the loop's belief of the current)."""
    return type(cur) is ForecastCurrent and type(cur.base) is VortexCurrent and cur.frozen


def _forecast_tables(cur: ForecastCurrent) -> tuple:
    """Vortex tables of the pattern's one snapshot and the forecast's corrections."""
    depths, cx, cy, g2pi, inv_ell2, wfac, _ = K.cached_vortex_tables(cur.base)
    k = int(cur.base.snapshot_index(cur.base_time))
    one = slice(k, k + 1)
    vortex = (depths, *(K.frozen(a[one]) for a in (cx, cy, g2pi, inv_ell2, wfac)),
              math.inf)
    return vortex, _correction_tables(cur)


def _correction_tables(cur: ForecastCurrent) -> tuple:
    """A forecast's bias, HADCP sites, residuals, ``ℓ²`` and prior, as the kernel takes them."""
    return (K.frozen(np.reshape(cur.bias, 3)), K.frozen(np.reshape(cur.sites, (-1, 3))),
            K.frozen(np.reshape(cur.residuals, (-1, 3))),
            float(cur.length_scale) ** 2, float(cur.prior))


def _gridded(cur):
    """``(field, t_fixed)`` if ``cur`` is a gridded field or a forecast on one, else None.

    ``t_fixed`` is the time a frozen forecast reads its pattern at (NaN: the field is
    read at each segment's mid-time, as it varies).
    """
    from armpa_opt.world.gridded import GriddedCurrent

    if type(cur) is GriddedCurrent:
        return cur, math.nan
    if type(cur) is ForecastCurrent and type(cur.base) is GriddedCurrent:
        return cur.base, (float(cur.base_time) if cur.frozen else math.nan)
    return None


def supported(problem: CostedLeg) -> bool:
    """Whether the compiled cost handles this problem's current field."""
    cur = problem.current
    if not K.enabled():
        return False
    if type(cur) is VortexCurrent or (cur.time_variation is TimeVariation.STEADY
                                      and type(cur) is not ForecastCurrent):
        return True
    if type(cur) is ForecastCurrent:
        return _is_forecast(cur) or _gridded(cur) is not None
    return _gridded(cur) is not None


def _vortex_table(problem: CostedLeg, vortex: tuple, mode: int) -> tuple:
    """The bicubic table of the field's snapshots the leg can meet (``VT.NONE``: none).

    A forecast reads one snapshot; a vortex field every snapshot from the one in
    force at the leg's start on (times only grow along a path). Tables are kept per
    field object and leg window, so re-planned legs in the same window share one.
    """
    cur = problem.current
    owner = cur.base if mode == _FORECAST else cur
    n_snap = vortex[1].shape[0]
    if mode == _FORECAST:
        first = 0
        key: tuple = ("forecast", int(cur.base.snapshot_index(cur.base_time)), problem.bounds,
                      problem.speed)
    else:
        period = vortex[6]
        first = int(min(max(math.floor(problem.t0 / period), 0.0), n_snap - 1.0))
        key = ("vortex", first, problem.bounds, problem.speed)
    kept = _BAKED.setdefault(owner, {})
    table = kept.get(key)
    if table is None:
        built = VT.build(vortex, np.arange(first, n_snap), problem.bounds,
                         VT.TOLERANCE * problem.speed)
        table = VT.NONE if built is None else (*built[:6], first, True)
        if len(kept) >= _BAKED_PER_FIELD:
            kept.pop(next(iter(kept)))
        kept[key] = table
    return table


def _tables(problem: CostedLeg) -> tuple:
    tab = _TABLES.get(problem)
    if tab is None:
        cur = problem.current
        gridded = _gridded(cur)
        mode = (_VORTEX if type(cur) is VortexCurrent else _FORECAST if _is_forecast(cur)
                else _GRIDDED if gridded is not None
                else _STILL if type(cur) is NoCurrent else _STEADY)
        vortex = K.cached_vortex_tables(cur) if mode == _VORTEX else _NO_VORTEX
        forecast = _NO_FORECAST
        grid_cur = _NO_GRIDDED
        if mode == _FORECAST:
            vortex, forecast = _forecast_tables(cur)
        table = (_vortex_table(problem, vortex, mode)
                 if mode in (_VORTEX, _FORECAST)
                 and getattr(problem, "current_sampling", "exact") == "table" else VT.NONE)
        if mode == _GRIDDED:
            field, t_fixed = gridded
            grid_cur = (*field.kernel_tables(), t_fixed)
            if type(cur) is ForecastCurrent:
                forecast = _correction_tables(cur)
        obs = (K.cached_obstacle_tables(problem.obstacles) if len(problem.obstacles)
               else _EMPTY_OBS)
        grid = K.grid_tables(problem.grid) if problem.grid is not None else _NO_GRID
        v = problem.vehicle
        w = problem.weights.as_dict()
        # |dz| <= h·tan_pitch proves |atan2(dz, h)| below pitch_max (room left for rounding)
        tan_pitch = (math.tan(v.pitch_max) * (1.0 - 1e-9) if v.pitch_max < 0.5 * math.pi
                     else math.inf)
        limits = K.frozen([v.depth_min, v.depth_max, v.u_max, v.sway_max, v.yaw_rate_max,
                           problem.coast_margin, problem.obstacle_margin, v.pitch_max,
                           tan_pitch], dtype=float)
        weights = K.frozen([w[k] for k in VIOLATION_KINDS])
        basis_t = K.frozen(problem.basis.matrix.T)
        tab = (mode, vortex, table, forecast, grid_cur, obs + (K.obstacle_slopes(*obs[:3]),),
               problem.grid is not None, grid, limits, weights, basis_t,
               K.frozen(problem.start), K.frozen(problem.goal))
        _TABLES[problem] = tab
    return tab


def path_costs(problem: CostedLeg, X: np.ndarray) -> np.ndarray:
    """Cost (6-14) of decision vectors ``(pop, 3n)`` with the compiled kernel."""
    X = K.frozen(X)
    (mode, vortex, table, forecast, grid_cur, obs, has_grid, grid, limits, weights, basis_t, start,
     goal) = _tables(problem)
    if mode == _STEADY:
        pts = problem.sample(X)
        mid = 0.5 * (pts[:, 1:] + pts[:, :-1])
        cpre = K.frozen(problem.current.velocity(mid, problem.t0))
    else:
        cpre = _NO_CPRE
    scalars = (float(problem.t0), float(problem.speed), problem.kinematics == "crab",
               MIN_GROUND_FRACTION * problem.speed, mode)
    tail = (*vortex, *table, *forecast, *grid_cur, *obs, has_grid, *grid, limits, weights,
            float(problem.reference), problem.objective == "time")

    def rows(a: int, b: int) -> np.ndarray:  # each path alone: any split, the same costs
        whole = a == 0 and b == len(X)
        return _cost_kernel(X if whole else K.frozen(X[a:b]), basis_t, start, goal, *scalars,
                            cpre if mode != _STEADY or whole else K.frozen(cpre[a:b]), *tail)

    parts = run_chunks(rows, len(X))
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


@K.jit
def _sample_axis(X, q, c, basis_t, start, goal, pts):
    """(6-9) coordinate ``c`` of the samples of decision vector ``X[q]`` into ``pts[c]``.

    ``basis_t`` is the ``(n+2, m)`` transposed basis; the terms are added in the order
    free control points, start, goal (zero entries add exactly ±0), with SIMD code
    over the samples.
    """
    n_free = basis_t.shape[0] - 2
    m = basis_t.shape[1]
    for k in range(m):
        pts[c, k] = 0.0
    for j in range(n_free):
        a = X[q, 3 * j + c]
        for k in range(m):
            pts[c, k] += basis_t[j + 1, k] * a
    a = start[c]
    for k in range(m):
        pts[c, k] += basis_t[0, k] * a
    a = goal[c]
    for k in range(m):
        pts[c, k] += basis_t[n_free + 1, k] * a
    pts[c, 0] = start[c]
    pts[c, m - 1] = goal[c]


@K.jit
def _segments(px, py, pz, seg):
    """Differences, length, unit tangent, left normal and midpoint of every segment.

    Rows of ``seg``: dx, dy, dz, ds, tx, ty, tz, nx, ny, mx, my, mz and the horizontal
    length. (Loops of a few rows each: one loop writing them all is not compiled to
    SIMD code.)
    """
    n = px.shape[0] - 1
    for k in range(n):
        seg[0, k] = px[k + 1] - px[k]
        seg[1, k] = py[k + 1] - py[k]
        seg[2, k] = pz[k + 1] - pz[k]
    for k in range(n):
        seg[12, k] = math.sqrt(seg[0, k] * seg[0, k] + seg[1, k] * seg[1, k])
    for k in range(n):
        dx = seg[0, k]
        dy = seg[1, k]
        dz = seg[2, k]
        ds = math.sqrt(dx * dx + dy * dy + dz * dz)
        inv = max(ds, 1e-12)
        seg[3, k] = ds
        seg[4, k] = dx / inv
        seg[5, k] = dy / inv
        seg[6, k] = dz / inv
    for k in range(n):
        tx = seg[4, k]
        ty = seg[5, k]
        hh = max(math.sqrt(tx * tx + ty * ty), 1e-12)
        seg[7, k] = -ty / hh
        seg[8, k] = tx / hh
    for k in range(n):
        seg[9, k] = 0.5 * (px[k + 1] + px[k])
        seg[10, k] = 0.5 * (py[k + 1] + py[k])
        seg[11, k] = 0.5 * (pz[k + 1] + pz[k])


@_inline
def _pitch_excess(dz, h, pitch_max, tan_pitch):
    """(7-1) excess of the track pitch over ``pitch_max``, ``h`` the horizontal length.

    (Scalar helpers hold the library calls: a compiled function that takes arrays
    and makes a call pays reference counting on every array.)
    """
    if abs(dz) <= h * tan_pitch:
        return 0.0  # |pitch| < pitch_max: the excess is exactly 0
    pitch = math.atan2(-dz, h)
    return max(abs(pitch) - pitch_max, 0.0)


@K.jit
def _layer_weights(seg, nseg, depths, lay, lw, d_lo, d_hi):
    """Lower layer ``l0`` and its weight ``w0`` at every midpoint, as :func:`K.vortex_point`.

    ``l0`` is ``searchsorted(depths, z, "right") − 1`` clipped to ``[0, L−2]``: the number
    of inner layer depths ``<= z`` (``z`` clipped to the layers), found in SIMD loops over
    the midpoints (``d_lo, d_hi``: work arrays).
    """
    n_layers = depths.shape[0]
    top = depths[n_layers - 1]
    second = depths[min(1, n_layers - 1)]
    for k in range(nseg):
        lay[k] = 0
        lw[k] = min(max(seg[11, k], depths[0]), top)  # the clipped depth, until the weights
        d_lo[k] = depths[0]
        d_hi[k] = second
    for layer in range(1, n_layers - 1):
        here = depths[layer]
        below = depths[layer + 1]
        for k in range(nseg):
            deeper = here <= lw[k]
            lay[k] = layer if deeper else lay[k]
            d_lo[k] = here if deeper else d_lo[k]
            d_hi[k] = below if deeper else d_hi[k]
    for k in range(nseg if n_layers > 1 else 0):
        lw[k] = (d_hi[k] - lw[k]) / (d_hi[k] - d_lo[k])
    for k in range(0 if n_layers > 1 else nseg):
        lw[k] = 1.0


@K.jit
def _run_end(k, ks, t_k, v_pred, seg, lay, nseg, period, n_snap):
    """End of the run of segments from ``k`` predicted to share snapshot ``ks`` and layers."""
    t_change = (ks + 1.0) * period if ks < n_snap - 1 else np.inf
    inv_v = 1.0 / v_pred  # (a prediction: the march itself divides)
    t = t_k + seg[3, k] * inv_v  # predicted time segment j is entered
    j = k + 1
    while j < nseg and j - k < _RUN and lay[j] == lay[k] and t < t_change:
        t += seg[3, j] * inv_v
        j += 1
    extra = 0
    while j < nseg and j - k < _RUN and lay[j] == lay[k] and extra < _RUN_MARGIN:
        j += 1
        extra += 1
    return j


@K.jit
def _field_run(k0, k1, ks, seg, lay, lw, depths, cx, cy, g2pi, inv_ell2, wfac, bx, by, box, acc,
               cu, cv, cw):
    """Vortex current at the midpoints of segments ``k0 .. k1-1`` in snapshot ``ks``.

    All share the layers ``l0, l0+1``; per point the result is that of
    :func:`armpa_opt.world._kernels.vortex_point` with the same ``expm1`` as
    :func:`armpa_opt.world._kernels.vortex_layer_add`.
    """
    n = k1 - k0
    npad = (n + 3) & ~3  # whole SIMD lanes: the last point repeated
    for i in range(npad):
        src = min(k0 + i, k1 - 1)
        bx[i] = seg[9, src]
        by[i] = seg[10, src]
    box[0] = box[1] = bx[0]
    box[2] = box[3] = by[0]
    for i in range(1, n):
        box[0] = min(box[0], bx[i])
        box[1] = max(box[1], bx[i])
        box[2] = min(box[2], by[i])
        box[3] = max(box[3], by[i])
    l0 = lay[k0]
    n_used = 2 if depths.shape[0] > 1 else 1
    for s in range(n_used):
        need = False  # a layer of weight 0 at every point adds exactly 0: skip it
        for i in range(n):
            wt = lw[k0 + i] if s == 0 else 1.0 - lw[k0 + i]
            need = need or wt != 0.0
        # (no branch around the inlined call: it would cost reference counting on every array)
        n_eval = npad if need else 0
        for c in range(3):
            for i in range(n_eval):
                acc[s, c, i] = 0.0
        K.vortex_layer_add(bx, by, n_eval, box, ks, l0 + s, cx, cy, g2pi, inv_ell2, wfac, acc,
                           s)
    for i in range(n):
        w0 = lw[k0 + i]
        u = 0.0
        v = 0.0
        w = 0.0
        for s in range(n_used):
            wt = w0 if s == 0 else 1.0 - w0
            if wt != 0.0:
                u += wt * acc[s, 0, i]
                v += wt * acc[s, 1, i]
                w += wt * acc[s, 2, i]
        cu[k0 + i] = u
        cv[k0 + i] = v
        cw[k0 + i] = w


@K.jit
def _forecast_field(seg, nseg, lay, lw, depths, cx, cy, g2pi, inv_ell2, wfac, bias, sites,
                    residuals, ell2, prior, bx, by, box, acc, cu, cv, cw, wsum):
    """A forecast's velocity at every midpoint, as ``ForecastCurrent._velocity``.

    The pattern (one vortex snapshot, in runs of midpoints sharing their layers) plus
    the bias, plus the HADCP correction ``Σ_i w_i r_i / (prior + Σ_i w_i)`` with
    ``w_i = exp(−½|p − s_i|² / ℓ²)``, in SIMD loops over the midpoints (the weight as
    ``1 + expm1``, branch-free; its absolute error is an ulp, ``exp(−40)`` far out).
    The forecast is steady, so the field does not depend on the march.
    """
    k = 0
    while k < nseg:
        j = k + 1
        while j < nseg and j - k < _RUN and lay[j] == lay[k]:
            j += 1
        _field_run(k, j, 0, seg, lay, lw, depths, cx, cy, g2pi, inv_ell2, wfac, bx, by, box,
                   acc, cu, cv, cw)
        k = j
    _add_corrections(seg, nseg, bias, sites, residuals, ell2, prior, acc, cu, cv, cw, wsum)


@K.jit
def _forecast_table_field(seg, nseg, lay, lw, two, tab, x0, y0, inv_h, nx, ny, cu, cv, cw):
    """A forecast's pattern at every midpoint, read from a table (before its corrections).

    Returns how many midpoints lie outside the table (:func:`_exact_outside` fills them).
    """
    n_out = 0
    for k in range(nseg):
        u, v, w, inside = VT.blend_value(tab, 0, lay[k], lw[k], two, seg[9, k], seg[10, k], x0,
                                         y0, inv_h, nx, ny)
        cu[k] = u
        cv[k] = v
        cw[k] = w
        n_out += 0 if inside else 1
    return n_out


@K.jit
def _exact_outside(seg, nseg, tab_x0, tab_y0, tab_ih, tab_nx, tab_ny, depths, cx, cy, g2pi,
                   inv_ell2, wfac, cu, cv, cw):
    """The analytic pattern at the midpoints outside a forecast's table."""
    for k in range(nseg):
        if not VT.covers((seg[9, k] - tab_x0) * tab_ih, (seg[10, k] - tab_y0) * tab_ih, tab_nx,
                         tab_ny):
            cu[k], cv[k], cw[k] = K.vortex_point(seg[9, k], seg[10, k], seg[11, k], 0, depths,
                                                 cx, cy, g2pi, inv_ell2, wfac)


@K.jit
def _add_corrections(seg, nseg, bias, sites, residuals, ell2, prior, acc, cu, cv, cw, wsum):
    """Add a forecast's bias and HADCP correction at every midpoint to ``cu, cv, cw``."""
    for k in range(nseg):
        cu[k] += bias[0]
        cv[k] += bias[1]
        cw[k] += bias[2]
    n_sites = sites.shape[0]
    for k in range(nseg if n_sites else 0):
        wsum[k] = 0.0
        acc[0, 0, k] = 0.0
        acc[0, 1, k] = 0.0
        acc[0, 2, k] = 0.0
    scale = -0.5 / ell2
    for i in range(n_sites):
        sx = sites[i, 0]
        sy = sites[i, 1]
        sz = sites[i, 2]
        ru = residuals[i, 0]
        rv = residuals[i, 1]
        rw = residuals[i, 2]
        for k in range(nseg):
            dx = seg[9, k] - sx
            dy = seg[10, k] - sy
            dz = seg[11, k] - sz
            q = min(-scale * (dx * dx + dy * dy + dz * dz), K.Q_MAX)
            w = K.expm1_neg(q) + 1.0
            acc[0, 0, k] += w * ru
            acc[0, 1, k] += w * rv
            acc[0, 2, k] += w * rw
            wsum[k] += w
    for k in range(nseg if n_sites else 0):
        den = prior + wsum[k]
        cu[k] += acc[0, 0, k] / den
        cv[k] += acc[0, 1, k] / den
        cw[k] += acc[0, 2, k] / den


@K.jit
def _gridded_mid(seg, k, t_k, dt_guess, speed, crab, floor, xs, ys, zs, ts, U, V, W, t_fixed,
                 au, av, aw):
    """Current at segment ``k``'s midpoint at its mid-time, as ``GriddedCurrent`` samples it.

    The fixed point ``dt = ds / v_g(p_{k+½}, t_k + dt/2)`` of
    :func:`armpa_opt.motion.kinematics._march_continuous`, solved segment by segment
    from ``dt_guess``; ``(au, av, aw)`` is added to the gridded value (a forecast's
    corrections); a finite ``t_fixed`` reads the field at that time instead (a frozen
    forecast). The midpoint's cell in x, y, z is found once: the iterations move in
    time only, blending the two time levels' trilinear values
    (:func:`armpa_opt.world._gridkernel.spatial_value`, the sampler's own arithmetic).
    """
    mx, my, mz = seg[9, k], seg[10, k], seg[11, k]
    tx, ty, tz = seg[4, k], seg[5, k], seg[6, k]
    ds = seg[3, k]
    G = _gridkernel
    z0, z1, fz = G.grid_axis(zs, mz)
    y0, y1, fy = G.grid_axis(ys, my)
    x0, x1, fx = G.grid_axis(xs, mx)
    frozen = t_fixed == t_fixed
    dt = dt_guess
    lo = -1
    su0 = sv0 = sw0 = su1 = sv1 = sw1 = 0.0
    u = v = w = 0.0
    for _ in range(MID_TIME_ITER):
        tq = t_fixed if frozen else t_k + 0.5 * dt
        t0, t1, ft = G.grid_axis(ts, tq)
        if t0 != lo:
            lo = t0
            su0 = G.spatial_value(U, t0, z0, z1, fz, y0, y1, fy, x0, x1, fx)
            sv0 = G.spatial_value(V, t0, z0, z1, fz, y0, y1, fy, x0, x1, fx)
            sw0 = G.spatial_value(W, t0, z0, z1, fz, y0, y1, fy, x0, x1, fx)
            su1 = G.spatial_value(U, t1, z0, z1, fz, y0, y1, fy, x0, x1, fx)
            sv1 = G.spatial_value(V, t1, z0, z1, fz, y0, y1, fy, x0, x1, fx)
            sw1 = G.spatial_value(W, t1, z0, z1, fz, y0, y1, fy, x0, x1, fx)
        gt = 1.0 - ft
        u = gt * su0 + ft * su1 + au
        v = gt * sv0 + ft * sv1 + av
        w = gt * sw0 + ft * sw1 + aw
        _, vg, ok = _ground_speed(u, v, w, tx, ty, tz, speed, crab, floor)
        new = ds / (max(vg, floor) if ok else floor)
        change = abs(new - dt)
        dt = new
        if frozen or change <= MID_TIME_TOL * new:
            break
    return u, v, w


@_inline
def _yaw_excess(ax, ay, bx, by, dt_in, dt_out, yaw_max):
    """(6-10) yaw-rate excess at the sample between segments ``(ax, ay)`` and ``(bx, by)``."""
    node = max(0.5 * (dt_out + dt_in), 1e-9)
    # the turn θ between the segments has tan θ = |cross| / dot; a bound on it below
    # the limit (with room for rounding) shows that the excess is exactly 0
    lim = yaw_max * node
    room = 1e-12 * ((abs(ax) + abs(ay)) * (abs(bx) + abs(by)))
    dot = ax * bx + ay * by - room
    cross = abs(ax * by - ay * bx) + room
    if lim >= 1e-5 and dot > 0.0 and cross <= dot * (lim * (1.0 - 1e-9)):
        return 0.0
    # heading change wrapped to (-π, π] (numpy: angle(exp(i·Δψ)))
    dpsi = math.atan2(by, bx) - math.atan2(ay, ax)
    if dpsi > math.pi:
        dpsi -= 2.0 * math.pi
    elif dpsi <= -math.pi:
        dpsi += 2.0 * math.pi
    return max(abs(dpsi / node) - yaw_max, 0.0)


@K.jit
def _obstacle_violation(px, py, pz, tt, m, n_times, o_times, o_centres, o_radius, o_growth,
                        o_t0, o_slopes, best, margin):
    """Summed shortfall of the obstacle clearance (at the time each sample is reached)."""
    n_obs = n_times.shape[0]
    for k in range(m if n_obs else 0):  # (one return: an early one costs reference counting)
        best[k] = np.inf
    for i in range(n_obs):
        n = n_times[i]
        rad = o_radius[i]
        grow = o_growth[i]
        t0i = o_t0[i]
        if n == 1:  # a fixed obstacle: SIMD over the samples
            ax, ay, az = o_centres[i, 0, 0], o_centres[i, 0, 1], o_centres[i, 0, 2]
            for k in range(m):
                dx = px[k] - ax
                dy = py[k] - ay
                dz = pz[k] - az
                d = math.sqrt(dx * dx + dy * dy + dz * dz) - (rad + grow * max(tt[k] - t0i, 0.0))
                best[k] = d if d < best[k] else best[k]
        elif n == 2:  # one straight track: K.obstacle_distance_one's branches as selects
            ta = o_times[i, 0]
            tb = o_times[i, 1]
            ax, ay, az = o_centres[i, 0, 0], o_centres[i, 0, 1], o_centres[i, 0, 2]
            bx, by, bz = o_centres[i, 1, 0], o_centres[i, 1, 1], o_centres[i, 1, 2]
            sx, sy, sz = o_slopes[i, 0, 0], o_slopes[i, 0, 1], o_slopes[i, 0, 2]
            for k in range(m):
                t = tt[k]
                after = t > tb
                on_end = t == tb
                s = t - tb if after else t - ta
                cxo = bx if on_end else (bx if after else ax) + s * sx
                cyo = by if on_end else (by if after else ay) + s * sy
                czo = bz if on_end else (bz if after else az) + s * sz
                dx = px[k] - cxo
                dy = py[k] - cyo
                dz = pz[k] - czo
                d = math.sqrt(dx * dx + dy * dy + dz * dz) - (rad + grow * max(t - t0i, 0.0))
                best[k] = d if d < best[k] else best[k]
        else:
            for k in range(m):
                d = K.obstacle_distance_one(px[k], py[k], pz[k], tt[k], i, n, o_times,
                                            o_centres, o_slopes, rad, grow, t0i)
                best[k] = d if d < best[k] else best[k]
    v = 0.0
    for k in range(m if n_obs else 0):
        v += max(margin - best[k], 0.0)
    return v


@K.jit
def _cost_kernel(X, basis_t, start, goal, t0, speed, crab, floor, mode, cpre,
                 depths, cx, cy, g2pi, inv_ell2, wfac, period,
                 tab, tab_x0, tab_y0, tab_ih, tab_nx, tab_ny, tab_first, use_tab,
                 fc_bias, fc_sites, fc_res, fc_ell2, fc_prior,
                 gxs, gys, gzs, gts, gU, gV, gW, g_tfix,
                 n_times, o_times, o_centres, o_radius, o_growth, o_t0, o_slopes,
                 has_grid, clr, ox, oy, res, xmin, xmax, ymin, ymax,
                 limits, weights, reference, objective_time):
    pop = X.shape[0]
    m = basis_t.shape[1]
    nseg = m - 1
    n_snap = cx.shape[0]
    two_layers = depths.shape[0] > 1
    depth_min, depth_max, u_max, sway_max, yaw_max = (limits[0], limits[1], limits[2],
                                                      limits[3], limits[4])
    coast_margin, obstacle_margin, pitch_max, tan_pitch = (limits[5], limits[6], limits[7],
                                                           limits[8])
    # work arrays, once per call (few kinds of array: each kind compiles its own np.empty)
    out = np.empty(pop)
    pts = np.empty((3, m))
    px = pts[0]
    py = pts[1]
    pz = pts[2]
    tt = np.empty(m)
    best = np.empty(m)
    ix = np.empty(m, dtype=np.int64)
    iy = np.empty(m, dtype=np.int64)
    fx = np.empty(m)
    fy = np.empty(m)
    seg = np.empty((13, nseg))
    dt = np.empty(nseg)
    lay = np.empty(nseg, dtype=np.int64)
    lw = np.empty(nseg)
    d_lo = np.empty(nseg)
    d_hi = np.empty(nseg)
    cu = np.empty(nseg)
    cv = np.empty(nseg)
    cw = np.empty(nseg)
    bx = np.empty(nseg + 3)
    by = np.empty(nseg + 3)
    acc = np.empty((2, 3, nseg + 3))
    box = np.empty(4)
    wsum = np.empty(nseg)
    for q in range(pop):
        for c in range(3):
            _sample_axis(X, q, c, basis_t, start, goal, pts)
        _segments(px, py, pz, seg)
        v_depth = 0.0
        for k in range(m):
            z = pz[k]
            v_depth += max(depth_min - z, 0.0) + max(z - depth_max, 0.0)
        v_pitch = 0.0
        for k in range(nseg):
            v_pitch += _pitch_excess(seg[2, k], seg[12, k], pitch_max, tan_pitch)
        if mode == 1 or mode == 3:
            _layer_weights(seg, nseg, depths, lay, lw, d_lo, d_hi)
        if mode == 3 and use_tab:
            if _forecast_table_field(seg, nseg, lay, lw, two_layers, tab, tab_x0, tab_y0, tab_ih,
                                     tab_nx, tab_ny, cu, cv, cw):
                _exact_outside(seg, nseg, tab_x0, tab_y0, tab_ih, tab_nx, tab_ny, depths, cx,
                               cy, g2pi, inv_ell2, wfac, cu, cv, cw)
            _add_corrections(seg, nseg, fc_bias, fc_sites, fc_res, fc_ell2, fc_prior, acc, cu,
                             cv, cw, wsum)
        elif mode == 3:
            _forecast_field(seg, nseg, lay, lw, depths, cx, cy, g2pi, inv_ell2, wfac, fc_bias,
                            fc_sites, fc_res, fc_ell2, fc_prior, bx, by, box, acc, cu, cv, cw,
                            wsum)
        if mode == 4:  # the forecast's corrections (steady), or zeros
            for k in range(nseg):
                cu[k] = 0.0
                cv[k] = 0.0
                cw[k] = 0.0
            _add_corrections(seg, nseg, fc_bias, fc_sites, fc_res, fc_ell2, fc_prior, acc, cu,
                             cv, cw, wsum)
        cum, t_k, length = 0.0, t0, 0.0
        v_surge = v_sway = v_ground = 0.0
        tt[0] = t0
        run_end, run_snap, v_pred = 0, -1, speed
        ks, ks_until = 0, -np.inf
        for k in range(nseg):
            ds = seg[3, k]
            tx, ty, tz = seg[4, k], seg[5, k], seg[6, k]
            if mode == 1:
                # snapshot in force when the segment is entered, field at its midpoint
                if t_k >= ks_until:
                    ks = int(min(max(math.floor(t_k / period), 0.0), n_snap - 1.0))
                    # t only grows: below this the index stays ks (room left for rounding)
                    ks_until = ((ks + 1.0) * period * (1.0 - 1e-12) if ks < n_snap - 1
                                else np.inf)
                if use_tab:
                    c_u, c_v, c_w, inside = VT.blend_value(tab, ks - tab_first, lay[k], lw[k],
                                                           two_layers, seg[9, k], seg[10, k],
                                                           tab_x0, tab_y0, tab_ih, tab_nx,
                                                           tab_ny)
                    if not inside:
                        c_u, c_v, c_w = K.vortex_point(seg[9, k], seg[10, k], seg[11, k], ks,
                                                       depths, cx, cy, g2pi, inv_ell2, wfac)
                    cu[k], cv[k], cw[k] = c_u, c_v, c_w
                elif k >= run_end or ks != run_snap:
                    run_end = _run_end(k, ks, t_k, v_pred, seg, lay, nseg, period, n_snap)
                    run_snap = ks
                    _field_run(k, run_end, ks, seg, lay, lw, depths, cx, cy, g2pi, inv_ell2,
                               wfac, bx, by, box, acc, cu, cv, cw)
                c_u, c_v, c_w = cu[k], cv[k], cw[k]
            elif mode == 3:
                c_u, c_v, c_w = cu[k], cv[k], cw[k]
            elif mode == 4:
                # the field at the midpoint when it is reached: dt = ds / v_g(mid, t_k + dt/2)
                # (the guess: the last segment's ground speed)
                c_u, c_v, c_w = _gridded_mid(seg, k, t_k, ds / v_pred, speed, crab, floor,
                                             gxs, gys, gzs, gts, gU, gV, gW, g_tfix, cu[k],
                                             cv[k], cw[k])
            elif mode == 2:
                c_u, c_v, c_w = 0.0, 0.0, 0.0
            else:
                c_u, c_v, c_w = cpre[q, k, 0], cpre[q, k, 1], cpre[q, k, 2]
            surge, vg, ok = _ground_speed(c_u, c_v, c_w, tx, ty, tz, speed, crab, floor)
            step = max(vg, floor) if ok else floor
            v_pred = step
            # (6-13) t_{k+1} = t_k + ds / v_g; a snapshot change inside the segment cuts it
            seg_dt = ds / step
            if mode == 1 and ks < n_snap - 1 and t_k + seg_dt > (ks + 1.0) * period:
                seg_dt, ok_cut = split_segment(px, py, pz, k, tx, ty, tz, ds, t_k, ks, speed,
                                               crab, floor, depths, cx, cy, g2pi, inv_ell2,
                                               wfac, period, n_snap, tab, tab_x0, tab_y0,
                                               tab_ih, tab_nx, tab_ny, tab_first, use_tab)
                ok = ok and ok_cut
            cum += seg_dt
            t_next = t0 + cum
            dt[k] = t_next - t_k
            t_k = t_next
            tt[k + 1] = t_k
            length += ds
            v_surge += max(surge - u_max, 0.0)
            sway = c_u * seg[7, k] + c_v * seg[8, k]
            v_sway += max(abs(sway) - sway_max, 0.0)
            if not ok:
                v_ground += 1.0
        # (6-14) coast and obstacle clearance of every sample at the time it is reached
        v_coast = 0.0
        if has_grid:
            K.grid_axis(px, m, ox, res, clr.shape[1], ix, fx)
            K.grid_axis(py, m, oy, res, clr.shape[0], iy, fy)
            for k in range(m):
                c_clr = K.grid_value(clr, ix[k], iy[k], fx[k], fy[k]) - K.outside_distance(
                    px[k], py[k], xmin, xmax, ymin, ymax)
                v_coast += max(coast_margin - c_clr, 0.0)
        v_obs = _obstacle_violation(px, py, pz, tt, m, n_times, o_times, o_centres, o_radius,
                                    o_growth, o_t0, o_slopes, best, obstacle_margin)
        v_yaw = 0.0
        for k in range(m - 2):
            v_yaw += _yaw_excess(seg[0, k], seg[1, k], seg[0, k + 1], seg[1, k + 1], dt[k],
                                 dt[k + 1], yaw_max)
        viol3 = v_yaw / (m - 2.0) if m > 2 else 0.0
        penalty = (0.0 + weights[0] * (v_depth / m) + weights[1] * (v_surge / nseg)
                   + weights[2] * (v_sway / nseg) + weights[3] * viol3
                   + weights[4] * (v_coast / m) + weights[5] * (v_obs / m)
                   + weights[6] * (v_ground / nseg) + weights[7] * (v_pitch / nseg))
        base = (t_k - t0) if objective_time else length
        c = base + reference * penalty
        out[q] = c if math.isfinite(c) else np.inf
    return out
