"""Bicubic tables of a vortex field's layers, for the compiled path cost (private).

The analytic Lamb–Oseen superposition (6-2) costs one exponential per vortex,
layer and point — most of a path's cost on a leg in a vortex current. Each
layer of each snapshot is smooth (the vortex cores are regular), so it is
tabulated once per leg on a square grid over the leg's operating window and
read by bicubic Hermite interpolation: at each node the value and the
derivatives ``∂x, ∂y, ∂x∂y`` of ``u, v, w`` (central differences of the
analytic field, step :data:`DIFF_STEP`), turned into each cell's 16 power-form
coefficients per component, read with Horner's rule at a point.
The depth blend of the layers is the field's own (linear between layers), so
the table changes nothing but the horizontal evaluation.

The accuracy is measured, not assumed: after a table is built, it is compared
with the analytic field at the centre and at both edge midpoints of every cell
of every layer and snapshot (where a cubic Hermite interpolant's error peaks);
if the largest difference exceeds half the tolerance (room for the points
between the probes) the spacing is shrunk (by at least :data:`SHRINK`) and the
table built again. A leg whose table would need more than :data:`MAX_NODES`
nodes is evaluated analytically instead.

What it buys, measured (``docs/performance.md``): the field's share of a path's
cost falls to about a third; the tolerance (:data:`TOLERANCE` of the vehicle
speed) keeps path costs within 1e-4 relative of the analytic field's.
"""

from __future__ import annotations

import math

import numpy as np

from armpa_opt.world import _kernels as K

TOLERANCE = 4e-5
"""Largest error of a tabulated current component, as a fraction of the vehicle speed."""
DIFF_STEP = 1e-3
"""Central-difference step of the node derivatives, as a fraction of the spacing."""
FIRST_SPACING = 0.5
"""First spacing tried, as a fraction of the smallest vortex radius ``ℓ``."""
SHRINK = 0.75
"""Largest factor of the spacing when a table misses the tolerance (the next spacing is
predicted from the ``h⁴`` fall of the error, between a quarter and this)."""
MAX_NODES = 200_000
"""Most table cells (snapshots × layers × grid nodes) a leg may take: 384 bytes each, so
at most about 77 MB a table."""
_COMPONENTS = 12  # u, ∂x u·h, ∂y u·h, ∂x∂y u·h²; the same for v and w
NONE = (K.frozen(np.zeros((1, 1, 1, 1, 48))), 0.0, 0.0, 1.0, 2, 2, 0, False)
"""The table arguments ``(table, x0, y0, 1/h, nx, ny, first snapshot, use)`` of no table."""


@K.jit
def _bake(x0, y0, h, nx, ny, snaps, cx, cy, g2pi, inv_ell2, wfac, out):
    """Node values and scaled derivatives of every layer of snapshots ``snaps`` into ``out``."""
    d = DIFF_STEP * h
    n_layers = cx.shape[1]
    for si in range(snaps.shape[0]):
        k = snaps[si]
        for layer in range(n_layers):
            for iy in range(ny):
                y = y0 + iy * h
                for ix in range(nx):
                    x = x0 + ix * h
                    f = K._layer_sum(x, y, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                    xp = K._layer_sum(x + d, y, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                    xm = K._layer_sum(x - d, y, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                    yp = K._layer_sum(x, y + d, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                    ym = K._layer_sum(x, y - d, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                    pp = K._layer_sum(x + d, y + d, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                    pm = K._layer_sum(x + d, y - d, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                    mp = K._layer_sum(x - d, y + d, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                    mm = K._layer_sum(x - d, y - d, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                    for c in range(3):
                        b = 4 * c
                        out[si, layer, iy, ix, b] = f[c]
                        out[si, layer, iy, ix, b + 1] = (xp[c] - xm[c]) * (h / (2.0 * d))
                        out[si, layer, iy, ix, b + 2] = (yp[c] - ym[c]) * (h / (2.0 * d))
                        out[si, layer, iy, ix, b + 3] = ((pp[c] - pm[c] - mp[c] + mm[c])
                                                         * (h * h / (4.0 * d * d)))


# p(s, t) = [1 s s² s³] · M · G · Mᵀ · [1 t t² t³]ᵀ for the Hermite data G of a cell
_HERMITE = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
                     [-3.0, 3.0, -2.0, -1.0], [2.0, -2.0, 1.0, 1.0]])


def _cell_coefficients(nodes: np.ndarray) -> np.ndarray:
    """Power-form coefficients ``(S, L, ny−1, nx−1, 48)`` of every cell from the node data.

    Per cell and component ``c`` the 16 entries ``48·… + 16c + 4i + j`` multiply
    ``s^i t^j`` (``s, t`` the point's place in the cell, 0–1 along x and y).
    """
    def corner(dy: int, dx: int, b: int) -> np.ndarray:
        ny, nx = nodes.shape[2] - 1, nodes.shape[3] - 1
        return nodes[:, :, dy:dy + ny, dx:dx + nx, b]

    out = np.empty((*nodes.shape[:2], nodes.shape[2] - 1, nodes.shape[3] - 1, 48))
    for c in range(3):
        f, fx, fy, fxy = (4 * c + q for q in range(4))
        # G[a, b]: rows value at s=0, s=1, slope at s=0, s=1; columns the same in t
        g = np.stack([
            np.stack([corner(0, 0, f), corner(1, 0, f), corner(0, 0, fy), corner(1, 0, fy)], -1),
            np.stack([corner(0, 1, f), corner(1, 1, f), corner(0, 1, fy), corner(1, 1, fy)], -1),
            np.stack([corner(0, 0, fx), corner(1, 0, fx), corner(0, 0, fxy), corner(1, 0, fxy)],
                     -1),
            np.stack([corner(0, 1, fx), corner(1, 1, fx), corner(0, 1, fxy), corner(1, 1, fxy)],
                     -1),
        ], -2)
        coef = _HERMITE @ g @ _HERMITE.T
        out[..., 16 * c:16 * c + 16] = coef.reshape(*coef.shape[:-2], 16)
    return out


@K.jit(inline="always")
def covers(gx, gy, nx, ny):
    """Whether grid coordinates ``(gx, gy)`` (in spacings from the first node) are in the table."""
    return gx >= 0.0 and gy >= 0.0 and gx <= nx - 1.0 and gy <= ny - 1.0


@K.jit(inline="always")
def layer_value(tab, si, layer, x, y, x0, y0, inv_h, nx, ny):
    """Tabulated ``(u, v, w, inside)`` of one layer at ``(x, y)`` (bicubic, power form).

    ``inside`` is False for a point outside the table (the values are then those of
    the nearest cell's polynomial, which the caller must not use).
    """
    gx = (x - x0) * inv_h
    gy = (y - y0) * inv_h
    inside = covers(gx, gy, nx, ny)
    ix = min(max(int(math.floor(gx)), 0), nx - 2)
    iy = min(max(int(math.floor(gy)), 0), ny - 2)
    s = gx - ix
    t = gy - iy
    u = 0.0
    v = 0.0
    w = 0.0
    for c in range(3):
        b = 16 * c
        r0 = tab[si, layer, iy, ix, b] + t * (tab[si, layer, iy, ix, b + 1] + t * (
            tab[si, layer, iy, ix, b + 2] + t * tab[si, layer, iy, ix, b + 3]))
        r1 = tab[si, layer, iy, ix, b + 4] + t * (tab[si, layer, iy, ix, b + 5] + t * (
            tab[si, layer, iy, ix, b + 6] + t * tab[si, layer, iy, ix, b + 7]))
        r2 = tab[si, layer, iy, ix, b + 8] + t * (tab[si, layer, iy, ix, b + 9] + t * (
            tab[si, layer, iy, ix, b + 10] + t * tab[si, layer, iy, ix, b + 11]))
        r3 = tab[si, layer, iy, ix, b + 12] + t * (tab[si, layer, iy, ix, b + 13] + t * (
            tab[si, layer, iy, ix, b + 14] + t * tab[si, layer, iy, ix, b + 15]))
        val = r0 + s * (r1 + s * (r2 + s * r3))
        if c == 0:
            u = val
        elif c == 1:
            v = val
        else:
            w = val
    return u, v, w, inside


@K.jit(inline="always")
def blend_value(tab, si, l0, w0, two, x, y, x0, y0, inv_h, nx, ny):
    """Tabulated ``(u, v, w, inside)`` of layers ``l0, l0 + 1`` blended with ``w0, 1 − w0``.

    ``two``: whether there is a second layer (a field of one layer has ``w0 = 1``; its
    one layer is then read twice, the second time with weight 0). Branch-free: an
    inlined helper called under a condition keeps a reference-count update of the
    table per call (an atomic operation: a quarter of a path's cost in a hot loop).
    """
    l1 = l0 + 1 if two else l0
    g = 1.0 - w0 if two else 0.0
    u, v, w, inside = layer_value(tab, si, l0, x, y, x0, y0, inv_h, nx, ny)
    a, b, c, _ = layer_value(tab, si, l1, x, y, x0, y0, inv_h, nx, ny)
    return u * w0 + g * a, v * w0 + g * b, w * w0 + g * c, inside


@K.jit(inline="always")
def point_value(tab, si, x, y, z, depths, x0, y0, inv_h, nx, ny):
    """Tabulated ``(u, v, w, inside)`` at ``(x, y, z)``, the layers blended in depth.

    The blend is that of :func:`armpa_opt.world._kernels.vortex_point`.
    """
    l0, w0 = K.depth_layer(z, depths)
    return blend_value(tab, si, l0, w0, depths.shape[0] > 1, x, y, x0, y0, inv_h, nx, ny)


@K.jit
def _max_error(tab, x0, y0, h, nx, ny, snaps, cx, cy, g2pi, inv_ell2, wfac):
    """Largest ``|table − analytic|`` of any component at every cell's centre and edge middles."""
    inv_h = 1.0 / h
    worst = 0.0
    for si in range(snaps.shape[0]):
        k = snaps[si]
        for layer in range(cx.shape[1]):
            for iy in range(ny - 1):
                for ix in range(nx - 1):
                    for probe in range(3):
                        x = x0 + (ix + (0.0 if probe == 2 else 0.5)) * h
                        y = y0 + (iy + (0.0 if probe == 1 else 0.5)) * h
                        u, v, w, _ = layer_value(tab, si, layer, x, y, x0, y0, inv_h, nx, ny)
                        e = K._layer_sum(x, y, k, layer, cx, cy, g2pi, inv_ell2, wfac)
                        worst = max(worst, abs(u - e[0]), abs(v - e[1]), abs(w - e[2]))
    return worst


def build(vortex: tuple, snaps: np.ndarray, bounds: tuple[float, float, float, float],
          tolerance: float) -> tuple | None:
    """A table of the snapshots ``snaps`` over ``bounds`` within ``tolerance`` (m/s), or None.

    Args:
        vortex: The field's kernel tables ``(depths, cx, cy, g2pi, inv_ell2, wfac, period)``.
        snaps: Snapshot indices to tabulate (slot ``i`` holds snapshot ``snaps[i]``).
        bounds: ``(xmin, xmax, ymin, ymax)`` the table must cover.
        tolerance: Largest error allowed of any component, m/s.

    Returns:
        ``(table, x0, y0, 1/h, nx, ny, h, measured error)``, or ``None`` when the
        tolerance would need more than :data:`MAX_NODES` nodes.
    """
    _, cx, cy, g2pi, inv_ell2, wfac, _ = vortex
    snaps = K.frozen(snaps, dtype=np.int64)
    xmin, xmax, ymin, ymax = bounds
    used = np.asarray(inv_ell2)[np.asarray(snaps)]
    h = FIRST_SPACING / math.sqrt(float(np.max(used))) if used.size else 1.0
    n_layers = cx.shape[1]
    while True:
        nx = max(int(math.ceil((xmax - xmin) / h)) + 3, 2)  # a cell of margin on each side
        ny = max(int(math.ceil((ymax - ymin) / h)) + 3, 2)
        if len(snaps) * n_layers * nx * ny > MAX_NODES:
            return None
        x0, y0 = xmin - h, ymin - h
        nodes = np.empty((len(snaps), n_layers, ny, nx, _COMPONENTS))
        _bake(x0, y0, h, nx, ny, snaps, cx, cy, g2pi, inv_ell2, wfac, nodes)
        tab = K.frozen(_cell_coefficients(nodes))
        err = _max_error(tab, x0, y0, h, nx, ny, snaps, cx, cy, g2pi, inv_ell2, wfac)
        if err <= 0.5 * tolerance:  # (half: room for points between the probes)
            return tab, x0, y0, 1.0 / h, nx, ny, h, float(err)
        # the error of a cubic Hermite table falls as h⁴: aim just below the tolerance
        h *= min(max(0.9 * (0.5 * tolerance / err) ** 0.25, 0.25), SHRINK)
