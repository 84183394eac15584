"""Compiled level-set step of the reachability front (private).

The front of the set reachable from the leg's start evolves by the Hamilton–Jacobi
equation ``φ_t + H(x, t, ∇φ) = 0`` (Lolla, Lermusiaux et al. 2014), with ``H`` the
support function of the set of ground velocities the vehicle can make good at
``(x, t)``: ``H(p) = max_v v·p`` over ``v = c + υ``, ``|υ| ≤ |υ|_max``, the
ground direction ``v̂`` limited where the crab model's sway limit forbids it
(``|c × v̂| ≤ sway_max``), and the best of several depths' currents.

Space: fifth-order WENO one-sided derivatives (Jiang & Peng 2000) and the local
Lax–Friedrichs numerical Hamiltonian (Osher & Shu 1991); time: the three-stage
TVD Runge–Kutta scheme (Shu & Osher 1988). Land and obstacles enter as the
constraint ``φ ≥ −d`` with ``d`` the signed distance to the blocked set
(Mitchell 2007), applied after every stage.

:func:`support` is the one place the velocity set is written down; the
backtracking of the optimal path reads its maximiser from it too.
"""

from __future__ import annotations

import math

import numpy as np

from armpa_opt.world._kernels import jit

_inline = jit(inline="always")
WENO_EPS = 1e-6
"""Smoothness-indicator regulariser of WENO5 (scaled by the squared cell size)."""


@_inline
def _weno(v1, v2, v3, v4, v5, eps):
    """WENO5 blend of the three third-order candidates of a one-sided derivative."""
    s1 = 13.0 / 12.0 * (v1 - 2.0 * v2 + v3) ** 2 + 0.25 * (v1 - 4.0 * v2 + 3.0 * v3) ** 2
    s2 = 13.0 / 12.0 * (v2 - 2.0 * v3 + v4) ** 2 + 0.25 * (v2 - v4) ** 2
    s3 = 13.0 / 12.0 * (v3 - 2.0 * v4 + v5) ** 2 + 0.25 * (3.0 * v3 - 4.0 * v4 + v5) ** 2
    a1 = 0.1 / (eps + s1) ** 2
    a2 = 0.6 / (eps + s2) ** 2
    a3 = 0.3 / (eps + s3) ** 2
    w = a1 + a2 + a3
    return (a1 * (2.0 * v1 - 7.0 * v2 + 11.0 * v3) + a2 * (-v2 + 5.0 * v3 + 2.0 * v4)
            + a3 * (2.0 * v3 + 5.0 * v4 - v5)) / (6.0 * w)


@_inline
def _crab_root(f2, cross2):
    d = f2 - cross2
    return math.sqrt(d) if d > 0.0 else 0.0


@jit
def support(cx, cy, px, py, speed, sway_max, cone):
    """``(H, vx, vy)``: the largest ``v·p`` over the ground velocities and its maximiser.

    ``c = (cx, cy)`` is the horizontal current, ``p`` the front's normal direction
    (any length). Without a binding sway limit the set is the disc ``c + speed·B``,
    whose support is ``speed·|p| + c·p`` at ``v = c + speed·p̂``. Where ``|c|`` is above
    the sway limit the ground direction must lie within ``asin(sway_max/|c|)`` of
    ``±ĉ``; the maximum is then at the unconstrained point if it is allowed, else on
    one of the four boundary rays (at the end of the allowed speed range that ``p``
    favours), or at rest (holding station, when the vehicle outruns the current).

    ``cone`` picks the ground directions where the sway limit binds: ``+1`` only those
    about ``+ĉ`` (with the current), ``-1`` only those about ``−ĉ``, ``0`` both. The two
    are disjoint there, so a vehicle can only change from one to the other where the
    current is below the limit; the front keeps one level set per cone (see
    :func:`armpa_opt.motion.reachability.arrival_front`) so that it never combines
    them (a zigzag through a forbidden heading).
    """
    pn = math.sqrt(px * px + py * py)
    cn = math.sqrt(cx * cx + cy * cy)
    if pn == 0.0:
        return 0.0, cx, cy
    ux, uy = px / pn, py / pn
    vx, vy = cx + speed * ux, cy + speed * uy
    h = speed * pn + cx * px + cy * py
    if cn <= sway_max:
        return h, vx, vy
    vn = math.sqrt(vx * vx + vy * vy)
    if abs(cx * vy - cy * vx) <= sway_max * vn and (cone == 0 or cone * (cx * vx + cy * vy) > 0):
        return h, vx, vy
    # the unconstrained direction is forbidden: best of the four boundary rays
    sa = sway_max / cn
    ca = math.sqrt(max(1.0 - sa * sa, 0.0))
    ex, ey = cx / cn, cy / cn
    root = _crab_root(speed * speed, sway_max * sway_max)
    best, bx, by = -math.inf, 0.0, 0.0
    if cn < speed:  # holding station is possible
        best = 0.0
    for k in range(4):
        sgn = 1.0 if k < 2 else -1.0
        if cone != 0 and sgn != cone:
            continue
        rot = 1.0 if k % 2 == 0 else -1.0
        dx = sgn * (ca * ex - rot * sa * ey)
        dy = sgn * (rot * sa * ex + ca * ey)
        along = cx * dx + cy * dy
        hi = along + root
        if hi <= 0.0:
            continue
        lo = max(along - root, 0.0)
        q = dx * px + dy * py
        lam = hi if q > 0.0 else lo
        val = lam * q
        if val > best:
            best, bx, by = val, lam * dx, lam * dy
    if best == -math.inf:  # no ground direction at all: drift (the current beats the vehicle)
        return cx * px + cy * py, cx, cy
    return best, bx, by


@jit
def rate(phi, cx, cy, speed, sway_max, cone, h, j0, j1, i0, i1, active, out):
    """``out = −Ĥ(φ)`` on the active nodes of rows ``j0:j1``, columns ``i0:i1`` (LLF, WENO5).

    ``cx, cy`` are ``(nz, ny, nx)``: the current at each candidate depth. Indices
    beyond the grid are clamped (zero-gradient walls). Inactive nodes (far from
    the front: see :func:`armpa_opt.motion.reachability.arrival_front`) get rate 0.
    """
    nz, ny, nx = cx.shape
    eps = WENO_EPS * h * h
    inv = 1.0 / h
    for j in range(j0, j1):
        jm3, jm2, jm1 = max(j - 3, 0), max(j - 2, 0), max(j - 1, 0)
        jp1, jp2, jp3 = min(j + 1, ny - 1), min(j + 2, ny - 1), min(j + 3, ny - 1)
        for i in range(i0, i1):
            if active[j, i] == 0:
                out[j, i] = 0.0
                continue
            im3, im2, im1 = max(i - 3, 0), max(i - 2, 0), max(i - 1, 0)
            ip1, ip2, ip3 = min(i + 1, nx - 1), min(i + 2, nx - 1), min(i + 3, nx - 1)
            r = phi[j]
            d1 = (r[im2] - r[im3]) * inv
            d2 = (r[im1] - r[im2]) * inv
            d3 = (r[i] - r[im1]) * inv
            d4 = (r[ip1] - r[i]) * inv
            d5 = (r[ip2] - r[ip1]) * inv
            d6 = (r[ip3] - r[ip2]) * inv
            pxm = _weno(d1, d2, d3, d4, d5, eps)
            pxp = _weno(d6, d5, d4, d3, d2, eps)
            e1 = (phi[jm2, i] - phi[jm3, i]) * inv
            e2 = (phi[jm1, i] - phi[jm2, i]) * inv
            e3 = (phi[j, i] - phi[jm1, i]) * inv
            e4 = (phi[jp1, i] - phi[j, i]) * inv
            e5 = (phi[jp2, i] - phi[jp1, i]) * inv
            e6 = (phi[jp3, i] - phi[jp2, i]) * inv
            pym = _weno(e1, e2, e3, e4, e5, eps)
            pyp = _weno(e6, e5, e4, e3, e2, eps)
            px = 0.5 * (pxm + pxp)
            py = 0.5 * (pym + pyp)
            hmax = -math.inf
            ax = 0.0
            ay = 0.0
            for k in range(nz):
                c1 = cx[k, j, i]
                c2 = cy[k, j, i]
                hk, _, _ = support(c1, c2, px, py, speed, sway_max, cone)
                if hk > hmax:
                    hmax = hk
                ax = max(ax, speed + abs(c1))
                ay = max(ay, speed + abs(c2))
            out[j, i] = -(hmax - 0.5 * ax * (pxp - pxm) - 0.5 * ay * (pyp - pym))


@jit
def constrain(phi, dist, j0, j1, i0, i1):
    """``φ = max(φ, −d)`` on the block: blocked cells (``d < 0``) stay unreached."""
    for j in range(j0, j1):
        for i in range(i0, i1):
            lim = -dist[j, i]
            if phi[j, i] < lim:
                phi[j, i] = lim


@jit
def rk3_step(phi, cx, cy, dist, speed, sway_max, cone, h, dt, j0, j1, i0, i1, active, k1,
             k2, out):
    """One TVD-RK3 step of ``phi`` into ``out`` on the block (``k1, k2, out`` scratch)."""
    ny, nx = phi.shape
    for j in range(ny):
        for i in range(nx):
            out[j, i] = phi[j, i]
            k2[j, i] = phi[j, i]
    rate(phi, cx, cy, speed, sway_max, cone, h, j0, j1, i0, i1, active, k1)
    for j in range(j0, j1):
        for i in range(i0, i1):
            k2[j, i] = phi[j, i] + dt * k1[j, i]
    constrain(k2, dist, j0, j1, i0, i1)
    rate(k2, cx, cy, speed, sway_max, cone, h, j0, j1, i0, i1, active, k1)
    for j in range(j0, j1):
        for i in range(i0, i1):
            k2[j, i] = 0.75 * phi[j, i] + 0.25 * (k2[j, i] + dt * k1[j, i])
    constrain(k2, dist, j0, j1, i0, i1)
    rate(k2, cx, cy, speed, sway_max, cone, h, j0, j1, i0, i1, active, k1)
    for j in range(j0, j1):
        for i in range(i0, i1):
            out[j, i] = phi[j, i] / 3.0 + 2.0 / 3.0 * (k2[j, i] + dt * k1[j, i])
    constrain(out, dist, j0, j1, i0, i1)


@jit
def record(phi_old, phi_new, t, dt, arrival):
    """Arrival times of the cells the front crossed in this step (linear in time)."""
    ny, nx = phi_old.shape
    n = 0
    for j in range(ny):
        for i in range(nx):
            a = phi_old[j, i]
            b = phi_new[j, i]
            if a > 0.0 and b <= 0.0 and arrival[j, i] == np.inf:
                arrival[j, i] = t + dt * a / (a - b)
                n += 1
    return n


@jit
def couple(phi_a, phi_b, free):
    """Where the current is below the sway limit the vehicle may change cone: both sets merge."""
    ny, nx = phi_a.shape
    for j in range(ny):
        for i in range(nx):
            if free[j, i] != 0:
                m = min(phi_a[j, i], phi_b[j, i])
                phi_a[j, i] = m
                phi_b[j, i] = m
