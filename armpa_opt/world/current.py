"""Ocean current fields (book 6.1.2, equations (6-2) and (6-3)).

Every field answers ``velocity(points, t)`` for points of shape ``(..., 3)``
(x east, y north, z depth down, metres) at times ``t`` (seconds, scalar or
broadcastable to ``points.shape[:-1]``) with ``(..., 3)`` velocities
``(u east, v north, w down)`` in m/s.

:class:`VortexCurrent` is the book's field: a superposition of Lamb–Oseen
vortices per depth layer, the layers' parameters drifting by a recursive
Gaussian step with depth, and every parameter taking a Gaussian random-walk
step at each update (6-3). All snapshots are drawn once from a seed, so
evaluation is a pure function of ``(points, t)``:

* **time**: piecewise constant — snapshot ``k = floor(t / update_period)``
  holds on ``[k·T, (k+1)·T)``; times before 0 use snapshot 0 and times past the
  horizon the last snapshot;
* **depth**: velocities are interpolated linearly between the two layers
  bracketing ``z``; above the first / below the last layer the edge layer holds.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from enum import Enum
from typing import ClassVar

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.rng import as_generator
from armpa_opt.world._validate import as_points, as_times

_CHUNK = 16_384  # points per evaluation chunk
_TINY = 1e-30  # keeps the Lamb–Oseen factor finite at r = 0 without changing it elsewhere


class TimeVariation(Enum):
    """How a current field changes in time (what a planner may assume)."""

    STEADY = "steady"
    """The same at every time: one evaluation per point suffices."""
    PIECEWISE = "piecewise"
    """Constant between snapshot changes: :meth:`CurrentField.snapshot_index` tells
    which snapshot is in force, :meth:`CurrentField.snapshot_start` when it begins."""
    CONTINUOUS = "continuous"
    """Any function of time: evaluate at the time each point is reached."""


class CurrentField(ABC):
    """Interface of every current field: a pure function of ``(points, t)``.

    A field declares how it varies in time (:attr:`time_variation`); a
    piecewise-constant field also numbers its snapshots. Planners decide how
    to integrate travel time from that declaration alone.
    """

    time_variation: ClassVar[TimeVariation] = TimeVariation.CONTINUOUS

    @property
    def n_snapshots(self) -> int:
        """Number of snapshots (1 unless the field is piecewise constant in time)."""
        return 1

    def snapshot_index(self, t: object) -> np.ndarray | int:
        """Index of the snapshot in force at time(s) ``t`` (0 for a field without any)."""
        tt = np.asarray(t, dtype=float)
        return 0 if tt.ndim == 0 else np.zeros(tt.shape, dtype=np.int64)

    def snapshot_start(self, k: int) -> float:
        """Time at which snapshot ``k`` takes over, seconds (0 for a field without any)."""
        return 0.0

    def issued_pattern(self, t: float) -> tuple[int, float]:
        """The forecast pattern a persistence forecast would hold at ``t``: ``(number, issued)``.

        A pattern is issued at each snapshot change (a field without snapshots: once, at
        0); a gridded ocean-model field issues one at each of its data's time steps.
        """
        k = int(self.snapshot_index(t))
        return k, float(self.snapshot_start(k)) if self.n_snapshots > 1 else 0.0

    def snapshot_time(self, k: int) -> float:
        """A time at which snapshot ``k`` is in force (the middle of its interval)."""
        k = int(k)
        if self.n_snapshots <= 1:
            return 0.0
        if k + 1 < self.n_snapshots:
            return 0.5 * (self.snapshot_start(k) + self.snapshot_start(k + 1))
        return self.snapshot_start(k) + 0.5 * (self.snapshot_start(k) - self.snapshot_start(k - 1))

    def velocity(self, points: object, t: object = 0.0) -> np.ndarray:
        """Current velocity ``(u, v, w)`` in m/s at ``points`` (``(..., 3)``) and times ``t``.

        Raises:
            InputError: If ``points`` or ``t`` have the wrong shape or NaN entries.
        """
        pts = as_points(points, 3, "points")
        times = as_times(t, pts.shape[:-1], "t")
        return self._velocity(pts, times)

    def sample(self, points: object, t: object = 0.0) -> np.ndarray:
        """The velocity as the planners evaluate it: :meth:`velocity` without range checks.

        A field defined only over a data range (a gridded ocean-model field) holds
        its edge values outside it here, where :meth:`velocity` refuses; the
        planners check a leg's coverage once, when the leg is built, and then
        evaluate candidate paths (some of which overrun the data) through this.
        Analytic fields are defined everywhere, so this is :meth:`velocity`.
        """
        return self.velocity(points, t)

    def land_at(self, xy: object) -> np.ndarray:
        """Where the field has no water (a gridded field's NaN cells): bool, ``xy.shape[:-1]``."""
        return np.zeros(np.shape(xy)[:-1], dtype=bool)

    @property
    def data_extent(self) -> tuple[float, float, float, float] | None:
        """``(xmin, xmax, ymin, ymax)`` the field is defined over (None: everywhere)."""
        return None

    def check_covers(self, bounds: tuple[float, float, float, float] | None = None,
                     depths: tuple[float, float] | None = None,
                     times: tuple[float, float] | None = None, what: str = "leg") -> None:
        """Refuse an area, depth range or time span outside the field's data (analytic: none)."""
        return None

    @property
    def has_land(self) -> bool:
        """Whether :meth:`land_at` can be true anywhere (the field carries a land mask)."""
        return False

    @abstractmethod
    def _velocity(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Evaluate on validated arrays (``t`` already broadcast to ``pts.shape[:-1]``)."""

    def speed_max_estimate(
        self, extent: tuple[float, float, float, float] = (0.0, 10_000.0, 0.0, 10_000.0),
        depths: tuple[float, ...] = (0.0, 50.0, 100.0),
        times: tuple[float, ...] = (0.0,),
        n: int = 80,
    ) -> float:
        """Largest horizontal speed on an ``n × n`` grid over ``extent`` (m/s).

        Args:
            extent: ``(xmin, xmax, ymin, ymax)`` sampled, metres.
            depths: Depths sampled.
            times: Times sampled.
            n: Grid points per axis.
        """
        xmin, xmax, ymin, ymax = extent
        gx, gy = np.meshgrid(np.linspace(xmin, xmax, n), np.linspace(ymin, ymax, n))
        best = 0.0
        for z in depths:
            pts = np.stack([gx, gy, np.full_like(gx, z)], axis=-1)
            for t in times:
                vel = self.velocity(pts, t)
                best = max(best, float(np.hypot(vel[..., 0], vel[..., 1]).max()))
        return best


@dataclass(frozen=True)
class NoCurrent(CurrentField):
    """Still water everywhere."""

    time_variation: ClassVar[TimeVariation] = TimeVariation.STEADY

    def _velocity(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        return np.zeros(pts.shape)


@dataclass(frozen=True)
class UniformCurrent(CurrentField):
    """The same velocity ``(u, v, w)`` (m/s) everywhere and always."""

    time_variation: ClassVar[TimeVariation] = TimeVariation.STEADY
    u: float = 0.0
    v: float = 0.0
    w: float = 0.0

    def __post_init__(self) -> None:
        for name in ("u", "v", "w"):
            if not math.isfinite(getattr(self, name)):
                raise ConfigError(name, "must be a finite speed in m/s")

    def _velocity(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        out = np.empty(pts.shape)
        out[..., 0], out[..., 1], out[..., 2] = self.u, self.v, self.w
        return out


@dataclass(frozen=True)
class ShearCurrent(CurrentField):
    """Linear shear ``u = k·(y − y0)``, ``v = w = 0`` (the Zermelo test field).

    Attributes:
        k: Shear rate in 1/s.
        y0: Northing of zero current in metres.
    """

    time_variation: ClassVar[TimeVariation] = TimeVariation.STEADY
    k: float = 0.001
    y0: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.k) and math.isfinite(self.y0)):
            raise ConfigError("k", "shear rate and y0 must be finite")

    def _velocity(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        out = np.zeros(pts.shape)
        out[..., 0] = self.k * (pts[..., 1] - self.y0)
        return out


@dataclass(frozen=True)
class VortexLayers:
    """Parameters of one time snapshot of a :class:`VortexCurrent`, all layers.

    Attributes:
        depths: Layer depths in metres, increasing, shape ``(L,)``.
        centres: Vortex centres ``(x0, y0)`` in metres, shape ``(L, n, 2)``.
        circulation: Circulations ℑ in m²/s (sign = sense of rotation), ``(L, n)``.
        radius: Core radii ℓ in metres, ``(L, n)``.
        gamma: Vertical-profile scale γ (dimensionless).
    """

    depths: np.ndarray
    centres: np.ndarray
    circulation: np.ndarray
    radius: np.ndarray
    gamma: float


def lamb_oseen(
    x: np.ndarray, y: np.ndarray, centres: np.ndarray, circulation: np.ndarray,
    radius: np.ndarray, gamma: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity of a superposition of Lamb–Oseen vortices (one layer).

    Args:
        x: East coordinates, any shape ``S``.
        y: North coordinates, shape ``S``.
        centres: ``(n, 2)`` vortex centres, or ``(n, 2) + S`` per point.
        circulation: ``(n,)`` circulations (or ``(n,) + S``).
        radius: ``(n,)`` core radii (or ``(n,) + S``).
        gamma: Scale of the vertical component (0 skips it).

    Returns:
        ``(u, v, w)`` arrays of shape ``S``.
    """
    u = np.zeros(np.shape(x))
    v = np.zeros(np.shape(x))
    w = np.zeros(np.shape(x))
    for j in range(len(circulation)):
        cx, cy = centres[j][0], centres[j][1]
        g, ell2 = circulation[j], radius[j] * radius[j]
        dx = x - cx
        dy = y - cy
        r2 = dx * dx + dy * dy + _TINY
        em1 = np.expm1(-r2 / ell2)  # exp(-r²/ℓ²) − 1, accurate near the core
        # (6-2) Lamb–Oseen vortex: u = −ℑ(y−y0)(1−e^{−r²/ℓ²})/(2πr²), v = +ℑ(x−x0)(…)
        f = (-em1) * (g / (2.0 * np.pi)) / r2
        u -= dy * f
        v += dx * f
        if gamma:
            # (6-2) vertical profile: Gaussian bump of covariance ℓ²·I, scaled so γ is a
            # fraction of the vortex's velocity scale ℑ/(2πℓ); exp(−r²/2ℓ²) = sqrt(e^{−r²/ℓ²})
            w += gamma * g / (2.0 * np.pi * np.sqrt(ell2)) * np.sqrt(em1 + 1.0)
    return u, v, w


@dataclass(frozen=True, eq=False)
class VortexCurrent(CurrentField):
    """Multi-layer, time-stepped Lamb–Oseen vortex field (6-2, 6-3).

    Build one with :meth:`random`; the constructor takes the precomputed parameter
    arrays (``K`` snapshots, ``L`` layers, ``n`` vortices).

    Attributes:
        depths: ``(L,)`` increasing layer depths in metres.
        centres: ``(K, L, n, 2)`` vortex centres in metres.
        circulation: ``(K, L, n)`` circulations in m²/s.
        radius: ``(K, L, n)`` core radii in metres.
        update_period: Seconds between snapshots (the book's update rate U_R).
        gamma: Vertical-profile scale γ.
    """

    time_variation: ClassVar[TimeVariation] = TimeVariation.PIECEWISE
    depths: np.ndarray
    centres: np.ndarray
    circulation: np.ndarray
    radius: np.ndarray
    update_period: float = 600.0
    gamma: float = 0.02

    def __post_init__(self) -> None:
        depths = np.asarray(self.depths, dtype=float).reshape(-1)
        centres = np.asarray(self.centres, dtype=float)
        circ = np.asarray(self.circulation, dtype=float)
        rad = np.asarray(self.radius, dtype=float)
        if centres.ndim != 4 or centres.shape[-1] != 2:
            raise ConfigError("centres", f"expected shape (K, L, n, 2), got {centres.shape}")
        k, n_layers, n = centres.shape[:3]
        if circ.shape != (k, n_layers, n) or rad.shape != (k, n_layers, n):
            raise ConfigError("circulation", "circulation and radius must have shape (K, L, n)")
        if depths.shape != (n_layers,) or np.any(np.diff(depths) <= 0):
            raise ConfigError("depths", f"need {n_layers} strictly increasing layer depths")
        if np.any(rad <= 0) or not np.all(np.isfinite(rad)):
            raise ConfigError("radius", "vortex radii must be finite and > 0")
        if not (math.isfinite(self.update_period) and self.update_period > 0):
            raise ConfigError("update_period", f"must be > 0 s, got {self.update_period}")
        for name, arr in (("depths", depths), ("centres", centres), ("circulation", circ),
                          ("radius", rad)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    # ---------------------------------------------------------------- structure
    @property
    def n_snapshots(self) -> int:
        """Number of precomputed time snapshots ``K``."""
        return self.centres.shape[0]

    @property
    def n_layers(self) -> int:
        """Number of depth layers ``L``."""
        return self.centres.shape[1]

    @property
    def n_vortices(self) -> int:
        """Vortices per layer ``n``."""
        return self.centres.shape[2]

    @property
    def snapshot_times(self) -> np.ndarray:
        """Start time of each snapshot, ``k · update_period``."""
        return np.arange(self.n_snapshots) * self.update_period

    @property
    def horizon(self) -> float:
        """Time after which the last snapshot holds, seconds."""
        return (self.n_snapshots - 1) * self.update_period

    def snapshot_start(self, k: int) -> float:
        """Time at which snapshot ``k`` takes over, ``k · update_period``."""
        return float(k) * self.update_period

    def snapshot_index(self, t: object) -> np.ndarray | int:
        """Index of the snapshot in force at time(s) ``t`` (clipped to ``[0, K−1]``)."""
        tt = np.asarray(t, dtype=float)
        k = np.clip(np.floor(tt / self.update_period), 0, self.n_snapshots - 1).astype(np.int64)
        return int(k) if k.ndim == 0 else k

    def layers(self, k: int) -> VortexLayers:
        """Parameters of snapshot ``k`` for every layer (for a symbolic rewrite)."""
        if not 0 <= k < self.n_snapshots:
            raise ConfigError("k", f"snapshot index must be in [0, {self.n_snapshots - 1}]")
        return VortexLayers(
            depths=self.depths, centres=self.centres[k], circulation=self.circulation[k],
            radius=self.radius[k], gamma=self.gamma,
        )

    def layer_weights(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower-layer index and its weight for linear interpolation in depth.

        Returns:
            ``(l0, w0)``: velocity = ``w0·layer[l0] + (1−w0)·layer[l0+1]``.
        """
        d = self.depths
        if len(d) == 1:
            return np.zeros(np.shape(z), dtype=np.int64), np.ones(np.shape(z))
        zc = np.clip(z, d[0], d[-1])
        l0 = np.clip(np.searchsorted(d, zc, side="right") - 1, 0, len(d) - 2)
        w0 = (d[l0 + 1] - zc) / (d[l0 + 1] - d[l0])
        return l0, w0

    # ---------------------------------------------------------------- evaluation
    def _velocity(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        from armpa_opt.world import _kernels

        if _kernels.enabled():
            shape = pts.shape[:-1]
            flat = _kernels.frozen(pts.reshape(-1, 3))
            kk = _kernels.frozen(np.atleast_1d(self.snapshot_index(t.reshape(-1))), np.int64)
            tab = _kernels.cached_vortex_tables(self)
            return _kernels.vortex_velocity(flat, kk, *tab[:6]).reshape(shape + (3,))
        return self._velocity_numpy(pts, t)

    def _velocity_numpy(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The numpy reference evaluation (what the compiled kernel must equal)."""
        shape = pts.shape[:-1]
        flat = pts.reshape(-1, 3)
        tt = t.reshape(-1)
        out = np.empty(flat.shape)
        if tt.size == 0 or np.all(tt == tt[0]):
            k = self.snapshot_index(tt[0]) if tt.size else 0
            self._eval_snapshot(int(k), flat, out)
        else:
            kk = np.asarray(self.snapshot_index(tt))
            for k in np.unique(kk):
                rows = np.nonzero(kk == k)[0]
                part = np.empty((rows.size, 3))
                self._eval_snapshot(int(k), flat[rows], part)
                out[rows] = part
        return out.reshape(shape + (3,))

    def _eval_snapshot(self, k: int, flat: np.ndarray, out: np.ndarray) -> None:
        """Fill ``out`` (N, 3) with snapshot ``k``'s field at ``flat`` (N, 3)."""
        # chunks keep the per-vortex temporaries in cache; every layer is evaluated
        # densely and weighted (cheaper than scattering points to their two layers)
        for s in range(0, flat.shape[0], _CHUNK):
            p = flat[s:s + _CHUNK]
            acc = out[s:s + _CHUNK]
            acc[:] = 0.0
            l0, w0 = self.layer_weights(p[:, 2])
            for layer in range(self.n_layers):
                wl = np.where(l0 == layer, w0, 0.0)
                if layer > 0:
                    wl += np.where(l0 == layer - 1, 1.0 - w0, 0.0)
                if not wl.any():
                    continue
                u, v, w = lamb_oseen(
                    p[:, 0], p[:, 1], self.centres[k, layer], self.circulation[k, layer],
                    self.radius[k, layer], self.gamma,
                )
                acc[:, 0] += wl * u
                acc[:, 1] += wl * v
                acc[:, 2] += wl * w

    # ---------------------------------------------------------------- generation
    @classmethod
    def random(
        cls,
        extent: tuple[float, float, float, float] = (0.0, 10_000.0, 0.0, 10_000.0),
        *,
        n_vortices: int = 6,
        n_layers: int = 3,
        depth_max: float = 100.0,
        horizon: float = 14_400.0,
        update_period: float = 600.0,
        noise: float = 0.3,
        layer_noise: float = 0.3,
        speed_max: float = 1.0,
        radius_range: tuple[float, float] = (0.05, 0.15),
        gamma: float = 0.02,
        seed: int | np.random.Generator | None = None,
    ) -> VortexCurrent:
        """Draw a vortex field over ``extent`` and its time evolution from a seed.

        Args:
            extent: ``(xmin, xmax, ymin, ymax)`` window the vortices live in, metres.
            n_vortices: Vortices per layer (book: 5–8).
            n_layers: Depth layers spread evenly over ``[0, depth_max]``.
            depth_max: Depth of the deepest layer, metres.
            horizon: Seconds of evolution to precompute.
            update_period: Seconds between random-walk steps (U_R).
            noise: Size of a random-walk step (book: 0.15–0.7). Per step the centres
                move by ``N(0, (0.25·noise·ℓ)²)`` per axis, and radius and circulation
                change by ``N(0, (0.05·noise)²)`` relative to their initial values.
            layer_noise: Same step sizes, applied recursively from one layer to the
                next deeper one.
            speed_max: All circulations are scaled together so that the largest
                horizontal speed over the window, layers and snapshots is this (m/s).
            radius_range: Core radii drawn uniformly in this range, as fractions of
                the window's shorter side.
            gamma: Vertical-profile scale γ of (6-2).
            seed: Seed or generator; the only source of randomness.
        """
        _check_positive(n_vortices=n_vortices, n_layers=n_layers, update_period=update_period,
                        speed_max=speed_max)
        if horizon < 0 or noise < 0 or layer_noise < 0 or depth_max < 0:
            raise ConfigError("noise", "horizon, noise, layer_noise and depth_max must be >= 0")
        rng = as_generator(seed)
        xmin, xmax, ymin, ymax = extent
        side = min(xmax - xmin, ymax - ymin)
        if not side > 0:
            raise ConfigError("extent", f"window must have positive size, got {extent}")
        n, n_l = int(n_vortices), int(n_layers)
        n_k = int(math.floor(horizon / update_period)) + 1
        lo = np.array([xmin, ymin])
        span = np.array([xmax - xmin, ymax - ymin])

        # surface layer at t = 0
        c0 = lo + rng.uniform(0.1, 0.9, size=(n, 2)) * span
        r0 = rng.uniform(*radius_range, size=n) * side
        g0 = rng.choice([-1.0, 1.0], size=n) * rng.uniform(0.5, 1.0, size=n)
        centres, radius, circ = _random_walk(rng, (c0, r0, g0), n_k, n_l, noise, layer_noise)
        depths = np.linspace(0.0, depth_max, n_l) if n_l > 1 else np.array([0.0])
        field = cls(depths, centres, circ, radius, update_period=update_period, gamma=gamma)
        peak = field.speed_max_estimate(
            extent, depths=tuple(depths), times=tuple(field.snapshot_times), n=48
        )
        scale = speed_max / peak if peak > 0 else 1.0
        return cls(depths, centres, circ * scale, radius, update_period=update_period,
                   gamma=gamma)


def _random_walk(rng: np.random.Generator, first: tuple[np.ndarray, np.ndarray, np.ndarray],
                 n_k: int, n_l: int, noise: float, layer_noise: float):
    """Vortex parameters per snapshot and layer from the surface layer at t = 0.

    Layers follow each other by a recursive step of size ``layer_noise``; each
    snapshot follows the previous one by a step of size ``noise`` (6-3).
    """
    c0, r0, g0 = first
    n = len(r0)

    def step(c: np.ndarray, r: np.ndarray, g: np.ndarray, s: float):
        # (6-3) Gaussian random-walk step of S°, ℓ and ℑ (also used between layers)
        c = c + rng.normal(0.0, 1.0, size=c.shape) * (0.25 * s * r0)[..., None]
        r = np.maximum(r + rng.normal(0.0, 0.05 * s, size=r.shape) * r0, 0.2 * r0)
        g = g + rng.normal(0.0, 0.05 * s, size=g.shape) * np.abs(g0)
        return c, r, g

    centres = np.empty((n_k, n_l, n, 2))
    radius = np.empty((n_k, n_l, n))
    circ = np.empty((n_k, n_l, n))
    c, r, g = c0, r0, g0
    for layer in range(n_l):
        if layer > 0:
            c, r, g = step(centres[0, layer - 1], radius[0, layer - 1],
                           circ[0, layer - 1], layer_noise)
        centres[0, layer], radius[0, layer], circ[0, layer] = c, r, g
    for k in range(1, n_k):
        for layer in range(n_l):
            centres[k, layer], radius[k, layer], circ[k, layer] = step(
                centres[k - 1, layer], radius[k - 1, layer], circ[k - 1, layer], noise
            )
    return centres, radius, circ


def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(name, f"must be > 0, got {value}")


MAX_SAMPLES = 64
"""HADCP bins kept in a :class:`ForecastCurrent` (the oldest are forgotten first)."""


@dataclass(frozen=True, eq=False)
class ForecastCurrent(CurrentField):
    """The current as the vehicle believes it: a pattern plus HADCP corrections.

    ``velocity(p, t) = base(p, t_b) + bias + Σ_i w_i(p) r_i / (prior + Σ_i w_i(p))``
    with ``t_b = base_time`` for a frozen forecast (the book's persistence of the last
    pattern: steady) and ``t_b = t`` otherwise (a forecast dataset of its own, which
    varies in time as it does),
    with ``w_i(p) = exp(−|p − s_i|² / 2ℓ²)`` for the HADCP bins ``s_i`` and their
    residuals ``r_i`` (measured minus the uncorrected forecast). Far from every
    bin the correction fades to zero and the pattern holds; at a bin it tends to
    the residual measured there.

    Attributes:
        base: The field the pattern is read from (the true field).
        base_time: Time the pattern was issued at (its snapshot start).
        bias: Forecast error of the pattern, ``(3,)`` m/s.
        sites: HADCP bin positions ``(n, 3)``.
        residuals: Measured minus uncorrected forecast at the bins ``(n, 3)``.
        length_scale: ℓ, metres over which a measurement is trusted.
        prior: Weight of the uncorrected pattern against the measurements.
        frozen: Read the base at ``base_time`` (steady) rather than at each time.
    """

    base: CurrentField
    base_time: float = 0.0
    bias: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sites: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    residuals: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    length_scale: float = 500.0
    prior: float = 0.25
    frozen: bool = True

    @property
    def time_variation(self) -> TimeVariation:  # type: ignore[override]
        """Steady when the pattern is frozen at ``base_time``; else as the base varies."""
        return TimeVariation.STEADY if self.frozen else self.base.time_variation

    @property
    def n_snapshots(self) -> int:
        """The base's snapshots when it is not frozen (one when it is)."""
        return 1 if self.frozen else self.base.n_snapshots

    def snapshot_index(self, t: object) -> np.ndarray | int:
        """The base's snapshot in force at ``t`` (0 when frozen)."""
        return super().snapshot_index(t) if self.frozen else self.base.snapshot_index(t)

    def snapshot_start(self, k: int) -> float:
        """When the base's snapshot ``k`` takes over (0 when frozen)."""
        return 0.0 if self.frozen else self.base.snapshot_start(k)

    def pattern(self, pts: np.ndarray, t: object = None) -> np.ndarray:
        """The uncorrected forecast at ``pts``: the pattern plus its bias.

        A frozen forecast reads the base at ``base_time``; a forecast that is not (a
        forecast dataset of its own, varying in time) reads it at ``t``.
        """
        when = self.base_time if self.frozen or t is None else t
        return np.asarray(self.base.sample(pts, when), dtype=float) + self.bias

    def _velocity(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        out = self.pattern(pts, t)
        if len(self.sites):
            flat = pts.reshape(-1, 3)
            d2 = ((flat[:, None, :] - self.sites[None]) ** 2).sum(-1)
            w = np.exp(-0.5 * d2 / self.length_scale**2)
            corr = (w @ self.residuals) / (self.prior + w.sum(axis=1))[:, None]
            out = out + corr.reshape(out.shape)
        return out

    def corrected(self, sites: np.ndarray, measured: np.ndarray,
                  t: float | None = None) -> ForecastCurrent:
        """This forecast with the HADCP measurements ``measured`` at ``sites`` (time ``t``)."""
        residuals = measured - self.pattern(sites, t)
        keep = slice(-MAX_SAMPLES, None)
        return ForecastCurrent(
            base=self.base,
            base_time=self.base_time,
            bias=self.bias,
            sites=np.vstack([self.sites, sites])[keep],
            residuals=np.vstack([self.residuals, residuals])[keep],
            length_scale=self.length_scale,
            prior=self.prior,
            frozen=self.frozen,
        )
