"""Exact Euclidean distance transform of a 2-D mask, compiled (private).

:func:`distance_to_background` gives what ``scipy.ndimage.distance_transform_edt``
gives for a 2-D boolean array — for every True cell the distance (in cells) to
the nearest False cell, 0 on False cells — bit for bit: the squared distances
are whole numbers found exactly by the lower envelope of parabolas
(Felzenszwalb & Huttenlocher, *Distance transforms of sampled functions*, 2012),
one pass down the columns and one along the rows, and the distance is their
square root. It exists because importing ``scipy.ndimage`` costs a one-shot
command a few tenths of a second (measured in ``docs/performance.md``); without
numba, ``scipy.ndimage`` is used.
"""

from __future__ import annotations

import numpy as np

from armpa_opt.world import _kernels as K


@K.jit
def _envelope(f, n, d, v, z):
    """Squared distance transform ``d[q] = min_p f[p] + (q − p)²`` of ``f[:n]`` (1-D)."""
    k = 0
    v[0] = 0
    z[0] = -np.inf
    z[1] = np.inf
    for q in range(1, n):
        s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        while s <= z[k]:
            k -= 1
            s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        k += 1
        v[k] = q
        z[k] = s
        z[k + 1] = np.inf
    k = 0
    for q in range(n):
        while z[k + 1] < q:
            k += 1
        d[q] = (q - v[k]) * (q - v[k]) + f[v[k]]


@K.jit
def _squared(mask):
    """Squared distances ``(ny, nx)`` of every True cell to the nearest False cell."""
    ny, nx = mask.shape
    big = 4.0 * (nx * nx + ny * ny) + 4.0  # above any squared distance in the array
    out = np.empty((ny, nx))
    size = max(nx, ny)
    f = np.empty(size)
    d = np.empty(size)
    v = np.empty(size, dtype=np.int64)
    z = np.empty(size + 1)
    for x in range(nx):
        for y in range(ny):
            f[y] = big if mask[y, x] else 0.0
        _envelope(f, ny, d, v, z)
        for y in range(ny):
            out[y, x] = d[y]
    for y in range(ny):
        for x in range(nx):
            f[x] = out[y, x]
        _envelope(f, nx, d, v, z)
        for x in range(nx):
            out[y, x] = d[x]
    return out


def distance_to_background(mask: np.ndarray) -> np.ndarray:
    """Distance (cells) of every True cell of a 2-D mask to the nearest False cell.

    A mask without any False cell has no background; as with scipy, the caller
    must handle it (the values are then meaningless).
    """
    mask = np.asarray(mask, dtype=bool)
    if not K.enabled():
        from scipy import ndimage

        return ndimage.distance_transform_edt(mask)
    return np.sqrt(_squared(K.frozen(mask, dtype=np.bool_)))
