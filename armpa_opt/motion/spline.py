"""Clamped B-spline paths through fixed leg ends (6-8, 6-9).

A leg path is a clamped B-spline of degree ``K - 1`` (cubic by default) whose
first and last control points are the leg's start and goal, with ``n`` free
3-D control points in between. Because the knot vector is clamped, the curve
starts and ends exactly at the leg ends. Sampling uses the B-spline design
matrix built once per problem, so a whole population of control-point sets is
turned into sample points with one matrix product. The matrix comes from de
Boor's recursion (:func:`design_matrix`), in the arithmetic order of
``scipy.interpolate.BSpline.design_matrix`` and equal to it bit for bit (a test
holds them together): importing ``scipy.interpolate`` would cost a one-shot
command a few tenths of a second.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from armpa_opt.core.errors import ConfigError


def clamped_knots(n_ctrl: int, degree: int) -> np.ndarray:
    """Uniform clamped knot vector on [0, 1] for ``n_ctrl`` control points.

    Args:
        n_ctrl: Total number of control points (fixed ends included).
        degree: Polynomial degree (3 for a cubic spline).
    """
    if n_ctrl < degree + 1:
        raise ConfigError("n_ctrl", f"needs at least degree + 1 = {degree + 1} control points")
    interior = np.linspace(0.0, 1.0, n_ctrl - degree + 1)
    return np.r_[np.zeros(degree), interior, np.ones(degree)]


def design_matrix(u: np.ndarray, knots: np.ndarray, degree: int) -> np.ndarray:
    """Values ``(len(u), n)`` of the ``n = len(knots) − degree − 1`` B-splines at ``u``.

    Row ``r`` holds the ``degree + 1`` non-zero basis values at ``u[r]`` in the
    interval ``knots[ℓ] <= u < knots[ℓ+1]`` (the last interval closed), by de Boor's
    recursion.
    """
    t = [float(v) for v in knots]
    k = degree
    n = len(t) - k - 1
    out = np.zeros((len(u), n))
    for r, x in enumerate(float(v) for v in u):
        ell = min(max(int(np.searchsorted(knots, x, side="right")) - 1, k), n - 1)
        h = [1.0] + [0.0] * k
        for j in range(1, k + 1):
            prev = h[:j]
            h[0] = 0.0
            for m in range(1, j + 1):
                xb, xa = t[ell + m], t[ell + m - j]
                if xb == xa:
                    h[m] = 0.0
                    continue
                w = prev[m - 1] / (xb - xa)
                h[m - 1] += w * (xb - x)
                h[m] = w * (x - xa)
        out[r, ell - k:ell + 1] = h
    return out


@functools.lru_cache(maxsize=64)
def _sampling(n_free: int, degree: int, samples: int) -> tuple[np.ndarray, ...]:
    """Knots, design matrix (ends pinned) and parameters of a basis, read-only, once per shape."""
    knots = clamped_knots(n_free + 2, degree)
    u = np.linspace(0.0, 1.0, samples)
    mat = design_matrix(u, knots, degree)
    # clamped ends: the first/last rows pick exactly the first/last control point
    mat[0] = 0.0
    mat[0, 0] = 1.0
    mat[-1] = 0.0
    mat[-1, -1] = 1.0
    for arr in (knots, mat, u):
        arr.setflags(write=False)
    return knots, mat, u


@dataclass(frozen=True, eq=False)
class SplineBasis:
    """Sampling operator of a clamped B-spline with fixed ends.

    The sample points of a path are ``B_free @ free + outer(B[:, 0], a) +
    outer(B[:, -1], b)``, with ``B`` the ``(m, n + 2)`` design matrix (6-9).

    Attributes:
        n_free: Number of free control points ``n`` (book: 5).
        degree: Spline degree (order ``K = degree + 1``; cubic default).
        samples: Number of sample points ``m`` along the path (ends included).
    """

    n_free: int = 5
    degree: int = 3
    samples: int = 120
    knots: np.ndarray = field(init=False, repr=False)
    matrix: np.ndarray = field(init=False, repr=False)
    params: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.n_free, int) or self.n_free < 1:
            raise ConfigError("n_ctrl", f"must be an integer >= 1, got {self.n_free!r}")
        if not isinstance(self.degree, int) or not 1 <= self.degree <= 5:
            raise ConfigError("degree", f"must be an integer in [1, 5], got {self.degree!r}")
        if self.n_free + 2 < self.degree + 1:
            raise ConfigError(
                "n_ctrl", f"degree {self.degree} needs at least {self.degree - 1} free points"
            )
        if not isinstance(self.samples, int) or self.samples < 3:
            raise ConfigError("samples", f"must be an integer >= 3, got {self.samples!r}")
        knots, mat, u = _sampling(self.n_free, self.degree, self.samples)
        for name, arr in (("knots", knots), ("matrix", mat), ("params", u)):
            object.__setattr__(self, name, arr)

    @property
    def n_var(self) -> int:
        """Length of the decision vector (``3 n``)."""
        return 3 * self.n_free

    def full_control(self, free: np.ndarray, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """All control points ``(..., n + 2, 3)`` from free ones ``(..., n, 3)``."""
        free = np.asarray(free, dtype=float)
        lead = free.shape[:-2]
        a = np.broadcast_to(np.asarray(start, dtype=float), (*lead, 1, 3))
        b = np.broadcast_to(np.asarray(goal, dtype=float), (*lead, 1, 3))
        return np.concatenate([a, free, b], axis=-2)

    def sample(self, X: np.ndarray, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Sample points for decision vectors.

        Args:
            X: Decision vectors ``(pop, 3 n)`` or one vector ``(3 n,)``; each row
                holds the free control points as ``x1, y1, z1, x2, ...``.
            start: Leg start ``(3,)``.
            goal: Leg goal ``(3,)``.

        Returns:
            Points of shape ``(pop, m, 3)`` (or ``(m, 3)`` for one vector).
        """
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        free = X.reshape(-1, self.n_free, 3)
        # (6-9) X = sum_i theta_i B_{i,K}: one product for the whole population
        pts = np.einsum("mj,pjc->pmc", self.matrix[:, 1:-1], free)
        pts += self.matrix[:, 0, None] * np.asarray(start, dtype=float)
        pts += self.matrix[:, -1, None] * np.asarray(goal, dtype=float)
        pts[:, 0] = start
        pts[:, -1] = goal
        return pts[0] if single else pts

    def fit(self, points: np.ndarray, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Least-squares free control points whose spline best follows ``points``.

        ``points`` (shape ``(k, 3)``, ``k >= 2``) is resampled at the basis'
        parameters by chord length; used to re-project a previous path onto a
        new leg with new end points.

        Returns:
            A decision vector ``(3 n,)``.
        """
        points = np.asarray(points, dtype=float)
        seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
        s = np.r_[0.0, np.cumsum(seg)]
        if s[-1] <= 0:
            target = np.repeat(points[:1], self.samples, axis=0)
        else:
            u = s / s[-1]
            target = np.stack(
                [np.interp(self.params, u, points[:, c]) for c in range(3)], axis=1
            )
        target[0], target[-1] = start, goal
        rhs = (
            target
            - self.matrix[:, :1] * np.asarray(start, dtype=float)
            - self.matrix[:, -1:] * np.asarray(goal, dtype=float)
        )
        free, *_ = np.linalg.lstsq(self.matrix[:, 1:-1], rhs, rcond=None)
        return free.reshape(-1)

    def straight(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Decision vector of the straight segment (Greville abscissae on the chord)."""
        k = self.degree
        greville = np.array(
            [self.knots[i + 1 : i + k + 1].mean() for i in range(self.n_free + 2)]
        )[1:-1]
        a, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        return (a + greville[:, None] * (b - a)).reshape(-1)
