"""The compiled march of a vortex field (private): segment times, currents, feasibility.

:func:`march_vortex` runs :func:`armpa_opt.motion.kinematics.march`'s piecewise rule
path by path for a :class:`~armpa_opt.world.current.VortexCurrent`; the fused path
cost (:mod:`armpa_opt.motion._fastcost`) uses the same segment steps
(:func:`_ground_speed`, :func:`_split_vortex`), so both march alike.
"""

from __future__ import annotations

import math

import numpy as np

from armpa_opt.world import _kernels as K
from armpa_opt.world import _vortextable as VT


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


@K.jit(inline="always")
def _field(x, y, z, kk, depths, cx, cy, g2pi, inv_ell2, wfac, tab, tab_x0, tab_y0, tab_ih,
           tab_nx, tab_ny, tab_first, use_tab):
    """``(u, v, w, inside)``: the vortex field at one point in snapshot ``kk``.

    With ``use_tab`` read from the table only (``inside``: whether it covers the
    point; the values are not the field's where it does not), else analytically.
    (No analytic fallback after a table read: a call under that condition keeps
    reference-count updates of the arrays, atomic operations, on every read.)
    """
    if use_tab:  # (a table's slots are its snapshots from tab_first on)
        return VT.point_value(tab, kk - tab_first, x, y, z, depths, tab_x0, tab_y0, tab_ih,
                              tab_nx, tab_ny)
    u, v, w = K.vortex_point(x, y, z, kk, depths, cx, cy, g2pi, inv_ell2, wfac)
    return u, v, w, True


@K.jit(inline="always")
def _split_vortex(px, py, pz, k, tx, ty, tz, ds, t_in, ks, speed, crab, floor, depths, cx, cy,
                  g2pi, inv_ell2, wfac, period, n_snap, tab, tab_x0, tab_y0, tab_ih, tab_nx,
                  tab_ny, tab_first, use_tab):
    """``(dt, ok, inside)`` of segment ``k`` entered at ``t_in`` (snapshot ``ks``), cut at changes.

    :func:`armpa_opt.motion.kinematics._split_time` step by step: each piece between
    snapshot changes is flown at the ground speed at its own midpoint in its own
    snapshot (the piece's length from the speed at the remaining midpoint, then
    corrected with the speed at the piece's midpoint). With ``use_tab`` the field is
    read from the bicubic table (slot ``snapshot − tab_first``,
    :mod:`armpa_opt.world._vortextable`), and ``inside`` says whether it covered every
    point read (if not, the caller flies the segment again on the analytic field:
    :func:`split_segment`).
    """
    ax, ay, az = px[k], py[k], pz[k]
    bx, by, bz = px[k + 1] - ax, py[k + 1] - ay, pz[k + 1] - az
    inv = 1.0 / max(ds, 1e-300)
    sigma = 0.0
    t = t_in
    kk = ks
    ok = True
    inside = True
    for _ in range(n_snap + 1):
        rem = ds - sigma
        f = (sigma + 0.5 * rem) * inv
        u, v, w, in_a = _field(ax + f * bx, ay + f * by, az + f * bz, kk, depths, cx, cy,
                               g2pi, inv_ell2, wfac, tab, tab_x0, tab_y0, tab_ih, tab_nx,
                               tab_ny, tab_first, use_tab)
        inside = inside and in_a
        _, vg, ok_a = _ground_speed(u, v, w, tx, ty, tz, speed, crab, floor)
        step = max(vg, floor) if ok_a else floor
        dt = rem / step
        t_switch = (kk + 1.0) * period if kk < n_snap - 1 else np.inf
        if t + dt <= t_switch or kk >= n_snap - 1:
            t += dt
            ok = ok and ok_a
            break
        span = max(t_switch - t, 0.0)
        s1 = min(span * step, rem)
        f = (sigma + 0.5 * s1) * inv
        u, v, w, in_1 = _field(ax + f * bx, ay + f * by, az + f * bz, kk, depths, cx, cy,
                               g2pi, inv_ell2, wfac, tab, tab_x0, tab_y0, tab_ih, tab_nx,
                               tab_ny, tab_first, use_tab)
        inside = inside and in_1
        _, vg1, ok1 = _ground_speed(u, v, w, tx, ty, tz, speed, crab, floor)
        step1 = max(vg1, floor) if ok1 else floor
        s1 = span * step1
        ok = ok and ok1
        t = t_switch
        if s1 >= rem:
            break
        sigma += s1
        kk += 1
    return t - t_in, ok, inside


@K.jit
def split_segment(px, py, pz, k, tx, ty, tz, ds, t_in, ks, speed, crab, floor, depths, cx, cy,
                  g2pi, inv_ell2, wfac, period, n_snap, tab, tab_x0, tab_y0, tab_ih, tab_nx,
                  tab_ny, tab_first, use_tab):
    """``(dt, ok)`` of a segment a snapshot change falls inside (:func:`_split_vortex`).

    With ``use_tab`` on the table, flown again on the analytic field if a point read
    lies outside it; each call passes ``use_tab`` as a constant, so that each copy
    of the inlined split has no branch between the two fields.
    """
    dt, ok, inside = 0.0, True, False
    if use_tab:
        dt, ok, inside = _split_vortex(px, py, pz, k, tx, ty, tz, ds, t_in, ks, speed, crab,
                                       floor, depths, cx, cy, g2pi, inv_ell2, wfac, period,
                                       n_snap, tab, tab_x0, tab_y0, tab_ih, tab_nx, tab_ny,
                                       tab_first, True)
    if not inside:
        dt, ok, _ = _split_vortex(px, py, pz, k, tx, ty, tz, ds, t_in, ks, speed, crab, floor,
                                  depths, cx, cy, g2pi, inv_ell2, wfac, period, n_snap, tab,
                                  tab_x0, tab_y0, tab_ih, tab_nx, tab_ny, tab_first, False)
    return dt, ok


@K.jit
def march_vortex(pts, t0, speed, crab, floor, depths, cx, cy, g2pi, inv_ell2, wfac, period):
    """Times ``(pop, m)``, midpoint currents ``(pop, m−1, 3)`` and feasibility of the march.

    :func:`armpa_opt.motion.kinematics.march`'s piecewise rule for a vortex field,
    path by path: each segment at its midpoint in the snapshot in force when it is
    entered, cut where a snapshot change falls inside it (:func:`_split_vortex`).
    """
    pop, m = pts.shape[0], pts.shape[1]
    n_snap = cx.shape[0]
    times = np.empty((pop, m))
    cur = np.empty((pop, m - 1, 3))
    feasible = np.empty((pop, m - 1), dtype=np.bool_)
    px = np.empty(m)
    py = np.empty(m)
    pz = np.empty(m)
    no_tab = np.zeros((1, 1, 1, 1, 48))  # the analytic field only
    for q in range(pop):
        for k in range(m):
            px[k] = pts[q, k, 0]
            py[k] = pts[q, k, 1]
            pz[k] = pts[q, k, 2]
        t = t0
        cum = 0.0
        times[q, 0] = t0
        for k in range(m - 1):
            dx, dy, dz = px[k + 1] - px[k], py[k + 1] - py[k], pz[k + 1] - pz[k]
            ds = math.sqrt(dx * dx + dy * dy + dz * dz)
            inv = max(ds, 1e-12)
            tx, ty, tz = dx / inv, dy / inv, dz / inv
            ks = int(min(max(math.floor(t / period), 0.0), n_snap - 1.0))
            u, v, w = K.vortex_point(0.5 * (px[k + 1] + px[k]), 0.5 * (py[k + 1] + py[k]),
                                     0.5 * (pz[k + 1] + pz[k]), ks, depths, cx, cy, g2pi,
                                     inv_ell2, wfac)
            _, vg, ok = _ground_speed(u, v, w, tx, ty, tz, speed, crab, floor)
            seg_dt = ds / (max(vg, floor) if ok else floor)
            if ks < n_snap - 1 and t + seg_dt > (ks + 1.0) * period:
                seg_dt, ok_cut, _ = _split_vortex(px, py, pz, k, tx, ty, tz, ds, t, ks, speed,
                                                  crab, floor, depths, cx, cy, g2pi, inv_ell2,
                                                  wfac, period, n_snap, no_tab, 0.0, 0.0, 1.0,
                                                  2, 2, 0, False)
                ok = ok and ok_cut
            cum += seg_dt
            t = t0 + cum
            times[q, k + 1] = t
            cur[q, k, 0] = u
            cur[q, k, 1] = v
            cur[q, k, 2] = w
            feasible[q, k] = ok
    return times, cur, feasible
