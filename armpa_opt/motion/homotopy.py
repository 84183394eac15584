"""Which side of each obstacle, vortex and island a path passes: its homotopy signature.

Two paths between the same ends are in the same homotopy class relative to a set of
features (points they cannot cross: an obstacle's centre, a vortex core, an island)
when the closed loop of one path and the other reversed winds around none of them
(:func:`sides_differ`). The signature of a single path (:func:`signature`) is, per
feature, the winding number of the loop the path makes with the straight chord back
from the goal; it names a class only while no feature lies on that chord (obstacles
are often drawn on it), so comparisons use the loop of the two paths.

Features of a leg (:func:`features`): the known obstacles' centres at the leg's start,
the vortex centres of the current in force at the start (the layer nearest the leg's
depth), and one interior point of every island of the map window (a land component
not touching the window's edge; a path cannot wind around land it cannot enclose).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from armpa_opt.motion.problem import LegProblem

SIGNS = {-1: "-", 0: "0", 1: "+"}


def features(problem: LegProblem) -> np.ndarray:
    """The leg's features ``(k, 2)``: obstacles, vortex cores and islands, in this order."""
    from armpa_opt.world.current import ForecastCurrent, VortexCurrent
    from armpa_opt.world.grid import WATER_MIN

    xmin, xmax, ymin, ymax = problem.bounds
    pts: list[np.ndarray] = []
    for o in problem.obstacles:
        pts.append(np.asarray(o.centre_at(problem.t0), dtype=float)[:2])
    cur = problem.current
    if isinstance(cur, ForecastCurrent):
        cur = cur.base
    if isinstance(cur, VortexCurrent):
        k = int(cur.snapshot_index(problem.t0))
        layer = int(np.argmin(np.abs(cur.depths - problem.start[2])))
        pts.extend(np.asarray(cur.centres[k, layer], dtype=float))
    grid = problem.grid
    if grid is not None:
        land = np.asarray(grid.values) < WATER_MIN
        labels, n = ndimage.label(land)
        edge = set(np.unique(np.r_[labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
        depth = ndimage.distance_transform_edt(land)
        for lab in range(1, n + 1):
            if lab in edge:
                continue
            inside = np.where(labels == lab, depth, -1.0)
            j, i = np.unravel_index(int(np.argmax(inside)), inside.shape)
            pts.append(np.array([grid.x_centres[i], grid.y_centres[j]]))
    if not pts:
        return np.empty((0, 2))
    out = np.array(pts, dtype=float)
    keep = (out[:, 0] > xmin) & (out[:, 0] < xmax) & (out[:, 1] > ymin) & (out[:, 1] < ymax)
    return out[keep]


def winding(points: np.ndarray, q: np.ndarray) -> int:
    """Winding number about ``q`` of the polygon ``points``, closed back to its first point."""
    d = np.asarray(points, dtype=float)[:, :2] - q
    a = np.arctan2(d[:, 1], d[:, 0])
    da = np.diff(np.r_[a, a[0]])
    da = (da + np.pi) % (2 * np.pi) - np.pi
    return int(round(da.sum() / (2 * np.pi)))


def signature(problem: LegProblem, points: np.ndarray, feats: np.ndarray | None = None) -> str:
    """The path's signature: per feature ``+``, ``-`` or ``0`` (loop with the chord back)."""
    feats = features(problem) if feats is None else feats
    pts = np.asarray(points, dtype=float)[:, :2]
    chord = np.linspace(problem.goal[:2], problem.start[:2], 50)[1:-1]
    loop = np.concatenate([pts, chord])
    return "".join(SIGNS[int(np.clip(winding(loop, q), -1, 1))] for q in feats)


def sides_differ(a: np.ndarray, b: np.ndarray, feats: np.ndarray) -> list[int]:
    """Features that paths ``a`` and ``b`` (same ends, ``(k, 2+)``) pass on different sides.

    The loop ``a`` then ``b`` reversed winds around exactly those features.
    """
    loop = np.concatenate([np.asarray(a, dtype=float)[:, :2],
                           np.asarray(b, dtype=float)[::-1, :2]])
    return [i for i, q in enumerate(feats) if winding(loop, q) != 0]
