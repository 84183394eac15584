"""Uncertain static and buoyant obstacles and sonar sensing (book 6.1.3, (6-4), (6-5)).

An obstacle is a sphere whose centre follows a sampled trajectory and whose
98 % collision boundary (the radius within which the object lies with 98 %
confidence) grows linearly with time from a reference time ``t0`` — the
book's linear uncertainty propagation (Fig 6.8 b).

* **static** (6-4): a fixed centre drawn between a leg's end points with a
  Gaussian offset, an uncertain radius ``N(r̄, σ_r)``;
* **buoyant** (6-5): carried by the local current and/or a self-propelled
  velocity in a random direction; the trajectory is integrated once (Heun
  steps) and :meth:`Obstacle.centre_at` interpolates it linearly, extrapolating
  at constant velocity past its ends.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from armpa_opt.core.checks import check_number
from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.rng import as_generator
from armpa_opt.world._validate import as_points, as_times
from armpa_opt.world.current import CurrentField

Z98 = 2.053748910631823
"""One-sided 98 % quantile of the standard normal: boundary = mean + Z98·σ."""

KINDS = ("static", "buoyant")


@dataclass(frozen=True, eq=False)
class Obstacle:
    """One obstacle: a sampled centre trajectory and a linearly growing boundary.

    Attributes:
        kind: ``"static"`` or ``"buoyant"``.
        times: ``(T,)`` increasing sample times of the trajectory, seconds.
        centres: ``(T, 3)`` centre positions at ``times``, metres.
        radius: 98 % collision-boundary radius at ``t0``, metres.
        growth: Boundary growth rate, m/s (``radius_at(t) = radius + growth·(t − t0)``).
        t0: Reference time of ``radius`` (the boundary does not shrink before it).
    """

    kind: str
    times: np.ndarray
    centres: np.ndarray
    radius: float
    growth: float = 0.0
    t0: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ConfigError("kind", f"must be one of {KINDS}, got {self.kind!r}")
        times = np.asarray(self.times, dtype=float).reshape(-1)
        centres = as_points(self.centres, 3, "centres").reshape(-1, 3)
        if len(times) != len(centres) or len(times) == 0:
            raise ConfigError("times", "need one time per centre sample (at least one)")
        if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
            raise ConfigError("times", "sample times must be finite and strictly increasing")
        if not (math.isfinite(self.radius) and self.radius >= 0):
            raise ConfigError("radius", f"must be >= 0 m, got {self.radius}")
        if not (math.isfinite(self.growth) and self.growth >= 0):
            raise ConfigError("growth", f"must be >= 0 m/s, got {self.growth}")
        times.setflags(write=False)
        centres.setflags(write=False)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "centres", centres)
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "growth", float(self.growth))
        object.__setattr__(self, "t0", float(self.t0))

    @classmethod
    def static(cls, centre: object, radius: float, growth: float = 0.0,
               t0: float = 0.0) -> Obstacle:
        """A static obstacle at ``centre`` (x, y, z) with boundary ``radius`` at ``t0``."""
        c = as_points(centre, 3, "centre").reshape(1, 3)
        return cls("static", np.array([t0]), c, radius, growth, t0)

    def centre_at(self, t: object) -> np.ndarray:
        """Centre position(s) at time(s) ``t``: shape ``t.shape + (3,)``."""
        tt = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(tt)):
            raise InputError("t: contains NaN or infinite times")
        if len(self.times) == 1:
            return np.broadcast_to(self.centres[0], tt.shape + (3,)).copy()
        flat = tt.reshape(-1)
        ts, cs = self.times, self.centres
        out = np.empty((flat.size, 3))
        for d in range(3):
            out[:, d] = np.interp(flat, ts, cs[:, d])
        # constant-velocity extrapolation beyond the sampled span
        before, after = flat < ts[0], flat > ts[-1]
        if before.any():
            vel = (cs[1] - cs[0]) / (ts[1] - ts[0])
            out[before] = cs[0] + (flat[before, None] - ts[0]) * vel
        if after.any():
            vel = (cs[-1] - cs[-2]) / (ts[-1] - ts[-2])
            out[after] = cs[-1] + (flat[after, None] - ts[-1]) * vel
        return out.reshape(tt.shape + (3,))

    def radius_at(self, t: object) -> np.ndarray | float:
        """98 % collision-boundary radius at time(s) ``t`` (grows linearly after ``t0``)."""
        tt = np.asarray(t, dtype=float)
        r = self.radius + self.growth * np.maximum(tt - self.t0, 0.0)
        return float(r) if r.ndim == 0 else r

    def velocity_at(self, t: float) -> np.ndarray:
        """Centre velocity (m/s) at time ``t`` from the sampled trajectory."""
        if len(self.times) == 1:
            return np.zeros(3)
        i = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0,
                        len(self.times) - 2))
        return (self.centres[i + 1] - self.centres[i]) / (self.times[i + 1] - self.times[i])


class ObstacleSet(Sequence[Obstacle]):
    """An immutable collection of obstacles with vectorised clearance.

    Args:
        obstacles: The obstacles (any iterable).
    """

    def __init__(self, obstacles: object = ()):
        self._obs: tuple[Obstacle, ...] = tuple(obstacles)  # type: ignore[arg-type]
        for o in self._obs:
            if not isinstance(o, Obstacle):
                raise InputError(f"obstacles: expected Obstacle items, got {type(o).__name__}")

    def __len__(self) -> int:
        return len(self._obs)

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return ObstacleSet(self._obs[i])
        return self._obs[i]

    def __iter__(self) -> Iterator[Obstacle]:
        return iter(self._obs)

    def __repr__(self) -> str:
        kinds = [o.kind for o in self._obs]
        return (f"ObstacleSet({kinds.count('static')} static, "
                f"{kinds.count('buoyant')} buoyant)")

    def __add__(self, other: ObstacleSet) -> ObstacleSet:
        return ObstacleSet(self._obs + tuple(other))

    def of_kind(self, kind: str) -> ObstacleSet:
        """The obstacles of one kind (``"static"`` or ``"buoyant"``)."""
        return ObstacleSet(o for o in self._obs if o.kind == kind)

    def centres_at(self, t: object) -> np.ndarray:
        """Centres of all obstacles at time(s) ``t``: shape ``(n_obs,) + t.shape + (3,)``."""
        tt = np.asarray(t, dtype=float)
        if not self._obs:
            return np.empty((0,) + tt.shape + (3,))
        return np.stack([o.centre_at(tt) for o in self._obs])

    def radii_at(self, t: object) -> np.ndarray:
        """Boundary radii of all obstacles at time(s) ``t``: ``(n_obs,) + t.shape``."""
        tt = np.asarray(t, dtype=float)
        if not self._obs:
            return np.empty((0,) + tt.shape)
        return np.stack([np.broadcast_to(o.radius_at(tt), tt.shape) for o in self._obs])

    def distances(self, points: object, t: object = 0.0) -> np.ndarray:
        """Signed distance of each point to each boundary: ``(n_obs,) + points.shape[:-1]``.

        Args:
            points: ``(..., 3)`` positions, metres.
            t: Times at which each point is reached (scalar or broadcastable).
        """
        pts = as_points(points, 3, "points")
        times = as_times(t, pts.shape[:-1], "t")
        out = np.empty((len(self._obs),) + pts.shape[:-1])
        for i, o in enumerate(self._obs):
            c = o.centre_at(times)
            out[i] = np.linalg.norm(pts - c, axis=-1) - o.radius_at(times)
        return out

    def clearance(self, points: object, t: object = 0.0) -> np.ndarray:
        """Signed distance to the nearest obstacle boundary (+inf without obstacles).

        Positive outside every boundary, negative inside one.

        Args:
            points: ``(..., 3)`` positions, metres.
            t: Times at which each point is reached (scalar or broadcastable).

        Raises:
            InputError: If ``points`` or ``t`` contain NaN or have incompatible shapes.
        """
        pts = as_points(points, 3, "points")
        times = as_times(t, pts.shape[:-1], "t")
        if not self._obs:
            return np.full(pts.shape[:-1], np.inf)
        from armpa_opt.world import _kernels

        if _kernels.enabled() and np.isfinite(times).all():
            tab = _kernels.cached_obstacle_tables(self)
            flat = _kernels.frozen(pts.reshape(-1, 3))
            tt = _kernels.frozen(np.broadcast_to(times, pts.shape[:-1]).reshape(-1))
            return _kernels.obstacle_clearance(
                flat, tt, *tab, _kernels.cached_obstacle_slopes(self)).reshape(pts.shape[:-1])
        return self.distances(pts, t).min(axis=0)


@dataclass(frozen=True)
class Sonar:
    """Forward-looking sonar: noisy estimates of obstacles within range.

    Attributes:
        range_m: Detection range in metres (to the obstacle's boundary).
        noise_std: Standard deviation of position and radius errors, metres.
        velocity_noise_std: Standard deviation of velocity errors, m/s.
        drift_uncertainty: Rate (m/s) at which a buoyant estimate's boundary grows on top
            of the true growth and the velocity error, for the unmodelled change of the
            current carrying it.
    """

    range_m: float = 300.0
    noise_std: float = 5.0
    velocity_noise_std: float = 0.05
    drift_uncertainty: float = 0.05

    def __post_init__(self) -> None:
        check_number(self.range_m, "range_m", strict=True, unit="m")
        check_number(self.noise_std, "noise_std", unit="m")
        check_number(self.velocity_noise_std, "velocity_noise_std", unit="m/s")
        check_number(self.drift_uncertainty, "drift_uncertainty", unit="m/s")

    def sense(self, truth: ObstacleSet, position: object, t: float,
              rng: int | np.random.Generator | None = None) -> ObstacleSet:
        """Estimates, at time ``t``, of the true obstacles within range of ``position``.

        Each estimate has a perturbed centre, a perturbed velocity (buoyant only,
        extrapolated at constant velocity), and a boundary inflated by ``Z98·noise_std``
        so it still covers the truth with high confidence; it grows from ``t`` at the
        true rate, plus, for buoyant objects, ``Z98·velocity_noise_std +
        drift_uncertainty`` for the growing error of the prediction.

        Args:
            truth: The true obstacles.
            position: Sensor position ``(x, y, z)``, metres.
            t: Measurement time, seconds.
            rng: Seed or generator for the measurement noise.
        """
        pos = as_points(position, 3, "position").reshape(3)
        if not math.isfinite(t):
            raise InputError("t: measurement time must be finite")
        gen = as_generator(rng)
        found = []
        for o in truth:
            c = o.centre_at(t)
            r = float(o.radius_at(t))
            if np.linalg.norm(c - pos) - r > self.range_m:
                continue
            c_est = c + gen.normal(0.0, self.noise_std, 3) if self.noise_std else c
            r_est = max(r + (gen.normal(0.0, self.noise_std) if self.noise_std else 0.0), 0.0)
            r_est += Z98 * self.noise_std
            growth = o.growth
            if o.kind == "buoyant":
                v_est = o.velocity_at(t) + gen.normal(0.0, self.velocity_noise_std, 3)
                times = np.array([t, t + 1.0])
                centres = np.stack([c_est, c_est + v_est])
                # uncertainty propagation: a constant-velocity prediction drifts from the
                # truth by the velocity error and by the change of the carrying current,
                # so the predicted boundary grows with the time since the measurement
                growth += Z98 * self.velocity_noise_std + self.drift_uncertainty
            else:
                times, centres = np.array([t]), c_est[None, :]
            found.append(Obstacle(o.kind, times, centres, r_est, growth, t))
        return ObstacleSet(found)


def _compiled_drift(current: CurrentField | None) -> bool:
    """Whether the drift of objects in ``current`` is integrated by the compiled kernel."""
    from armpa_opt.world import _kernels as K
    from armpa_opt.world.current import VortexCurrent

    return K.enabled() and type(current) is VortexCurrent


def drift_trajectory(start: object, current: CurrentField | None, t0: float, horizon: float,
                     self_velocity: object = (0.0, 0.0, 0.0), dt: float = 10.0,
                     depth_range: tuple[float, float] = (0.0, 100.0),
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Integrate drifting objects' paths with Heun steps: ``ẋ = c(x, t) + v_self``.

    Args:
        start: Initial position(s), ``(3,)`` or ``(m, 3)``.
        current: Field carrying the objects (None: still water).
        t0: Start time, seconds.
        horizon: Seconds to integrate.
        self_velocity: Self-propelled velocity, ``(3,)`` or ``(m, 3)``, m/s.
        dt: Largest step, seconds.
        depth_range: Depths are clipped to this range after every step.

    Returns:
        ``(times, centres)``: ``(T,)`` and ``(T, 3)`` (or ``(m, T, 3)`` for ``m`` starts).
    """
    x0 = as_points(start, 3, "start")
    single = x0.ndim == 1
    x = np.atleast_2d(x0).copy()
    vs = np.broadcast_to(as_points(self_velocity, 3, "self_velocity"), x.shape)
    if not (dt > 0 and horizon >= 0 and math.isfinite(horizon) and math.isfinite(t0)):
        raise ConfigError("dt", "step must be > 0, horizon >= 0 and both finite")
    n = max(int(math.ceil(horizon / dt)), 1)
    times = t0 + np.arange(n + 1) * (horizon / n if horizon > 0 else dt)
    out = np.empty((x.shape[0], n + 1, 3))
    out[:, 0] = x

    if _compiled_drift(current):
        from armpa_opt.world import _kernels as K

        tab = K.cached_vortex_tables(current)
        kk = K.frozen(np.atleast_1d(current.snapshot_index(times)), np.int64)
        out = K.vortex_drift(K.frozen(x), K.frozen(vs), K.frozen(times), kk, *tab[:6],
                             float(depth_range[0]), float(depth_range[1]))
        return times, (out[0] if single else out)

    def rate(p: np.ndarray, t: float) -> np.ndarray:
        # an object drifts on where the data ends (a gridded field holds its edge values):
        # the simulation, unlike a query, is never refused for leaving the data
        return vs if current is None else current.sample(p, t) + vs

    for i in range(n):
        h = times[i + 1] - times[i]
        k1 = rate(x, times[i])
        k2 = rate(x + h * k1, times[i + 1])
        x = x + 0.5 * h * (k1 + k2)
        x[:, 2] = np.clip(x[:, 2], depth_range[0], depth_range[1])
        out[:, i + 1] = x
    return times, (out[0] if single else out)


def generate_leg_obstacles(
    a: object, b: object, current: CurrentField | None = None, n_static: int = 2,
    n_buoyant: int = 2, rng: int | np.random.Generator | None = None, *,
    grid: object | None = None, t0: float = 0.0, horizon: float = 3600.0,
    radius_range: tuple[float, float] = (40.0, 120.0), radius_sigma_max: float = 20.0,
    growth_max: float = 0.02, offset_frac: float = 0.1, self_speed_sigma: float = 0.3,
    end_clearance: float = 50.0,
) -> ObstacleSet:
    """Draw the book's uncertain obstacles around a leg ``a → b`` (6-4, 6-5).

    Centres lie at a uniform fraction in [0.2, 0.8] of the leg plus a Gaussian
    offset of ``offset_frac × leg length`` per horizontal axis (depth: the leg's
    depth there plus ``N(0, 10 m)``, clipped to [0, 100]); when ``grid`` is given,
    centres on non-water cells, or whose boundary comes within ``end_clearance`` of
    either end of the leg, are redrawn (up to 50 tries; an obstacle that finds no
    place, as on a very short leg, is left out). The nominal radius is
    ``U(radius_range)``, its uncertainty ``σ_r ~ U(0, radius_sigma_max)``; the 98 %
    boundary at ``t0`` is ``r̄ + Z98·σ_r`` and grows at ``U(0, growth_max)`` m/s.
    Buoyant objects drift with ``current`` plus a self-propelled horizontal
    velocity in a random direction with speed ``|N(0, self_speed_sigma)|`` (6-5).

    Args:
        a: Leg start ``(x, y, z)``.
        b: Leg end ``(x, y, z)``.
        current: Field carrying the buoyant objects (None: still water).
        n_static: Number of static obstacles.
        n_buoyant: Number of buoyant obstacles.
        rng: Seed or generator.
        grid: Optional :class:`~armpa_opt.world.grid.GridMap` to keep centres in water.
        t0: Time the obstacles are created, seconds.
        horizon: Seconds of buoyant trajectory to integrate.
        radius_range: Range of nominal radii, metres.
        radius_sigma_max: Largest radius standard deviation, metres.
        growth_max: Largest boundary growth rate, m/s.
        offset_frac: Standard deviation of the centre offset as a fraction of the leg.
        self_speed_sigma: Scale of the self-propelled speed, m/s.
        end_clearance: Gap kept between an obstacle's initial boundary and the leg's ends, m.
    """
    pa = as_points(a, 3, "a").reshape(3)
    pb = as_points(b, 3, "b").reshape(3)
    if n_static < 0 or n_buoyant < 0:
        raise ConfigError("n_static", "obstacle counts must be >= 0")
    gen = as_generator(rng)
    sigma = max(offset_frac * float(np.linalg.norm((pb - pa)[:2])), 1.0)
    statics, floats = [], []
    for i in range(n_static + n_buoyant):
        r_bar = gen.uniform(*radius_range)
        sigma_r = gen.uniform(0.0, radius_sigma_max)
        growth = gen.uniform(0.0, growth_max)
        boundary = r_bar + Z98 * sigma_r  # (6-4) uncertain radius → 98 % boundary
        c = _draw_centre(gen, pa, pb, sigma, boundary + end_clearance, grid)
        if c is None:  # leg too short for this obstacle to sit between its ends
            continue
        if i < n_static:
            statics.append(Obstacle.static(c, boundary, growth, t0))
        else:
            # (6-5) buoyant: current drift plus a self-propelled random velocity
            floats.append((c, _self_velocity(gen, self_speed_sigma), boundary, growth))
    return ObstacleSet(statics + _drifting(floats, current, t0, horizon))


def _draw_centre(gen: np.random.Generator, pa: np.ndarray, pb: np.ndarray, sigma: float,
                 keep_off: float, grid: object | None) -> np.ndarray | None:
    """A centre for an obstacle of the leg ``pa → pb`` (``None`` after 50 failed tries).

    ``keep_off`` is the obstacle's boundary plus the clearance kept from the leg's ends.
    """
    # the leg's own end points must stay outside the boundary (with a margin):
    # an obstacle sitting on a waypoint leaves no collision-free way to reach it
    for _ in range(50):
        s = gen.uniform(0.2, 0.8)
        # (6-4) centre between the leg's ends with a Gaussian offset
        c = pa + s * (pb - pa)
        c = c + np.array([gen.normal(0, sigma), gen.normal(0, sigma), gen.normal(0, 10.0)])
        c[2] = min(max(c[2], 0.0), 100.0)
        if min(np.linalg.norm((c - pa)[:2]), np.linalg.norm((c - pb)[:2])) < keep_off:
            continue
        if grid is None or bool(grid.is_water(c[:2])):  # type: ignore[attr-defined]
            return c
    return None


def _self_velocity(gen: np.random.Generator, speed_sigma: float) -> np.ndarray:
    """(6-5) A horizontal velocity in a random direction, speed ``|N(0, speed_sigma)|``."""
    heading = gen.uniform(0.0, 2 * np.pi)
    speed = abs(gen.normal(0.0, speed_sigma))
    return np.array([speed * np.cos(heading), speed * np.sin(heading), 0.0])


def _drifting(floats: list[tuple[np.ndarray, np.ndarray, float, float]],
              current: CurrentField | None, t0: float, horizon: float) -> list[Obstacle]:
    """Buoyant obstacles ``(centre, self velocity, boundary, growth)`` on their drift tracks."""
    if not floats:
        return []
    times, tracks = drift_trajectory(np.stack([f[0] for f in floats]), current, t0,
                                     horizon, np.stack([f[1] for f in floats]))
    return [Obstacle("buoyant", times, track, boundary, growth, t0)
            for (_, _, boundary, growth), track in zip(floats, tracks, strict=True)]
