"""Time-optimal tracks in a planar current by shooting Zermelo's heading equation.

A vehicle holding water speed ``V`` along the heading ``θ`` (rad from east) in a
current ``(u, v)`` moves as ``ẋ = V cos θ + u``, ``ẏ = V sin θ + v``. Every
time-optimal track obeys Zermelo's navigation law (Zermelo 1931; Bryson & Ho,
*Applied Optimal Control*, §2.7)::

    θ̇ = sin²θ ∂v/∂x + sin θ cos θ (∂u/∂x − ∂v/∂y) − cos²θ ∂u/∂y

so the extremals from a start are a one-parameter family in the initial
heading ``θ0``. :func:`extremals` integrates a fan of them at once (RK4, the
field's gradient by central differences of :meth:`CurrentField.sample`, steps
cut at every snapshot change of a piecewise field, across which the heading is
continuous because the costate is), measures each one's signed miss of the goal
at its closest approach, and narrows every sign change of the miss with finer
fans until the track passes within ``tol`` metres of the goal. What comes back
is every extremal through the goal; the fastest of a homotopy class (a side of
a vortex) is that class's optimum, since in open water with the current slower
than the vehicle the optimum of a class is an extremal.

This is the 2-D problem at the start's depth: it is the reference for legs in
open water at one depth whose current does not vary with depth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.world.current import CurrentField, TimeVariation

__all__ = ["Extremal", "extremals", "fan"]

GRADIENT_STEP = 1.0
"""Central-difference step of the current's gradient, metres."""
_STENCIL = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]) * GRADIENT_STEP
_SUBSTEPS = 256  # points per step at which a closest approach is searched
_EPS = 1e-9  # stage times kept inside their step (a piecewise field's snapshot)
MAX_SPLIT = 3
"""Most sign changes of the miss followed inside one bracket per narrowing round."""


@dataclass(frozen=True, eq=False)
class Extremal:
    """One Zermelo extremal from the start through the goal.

    Attributes:
        theta0: Initial heading through the water, rad from east.
        time: Travel time from the start to the goal, s.
        points: Track ``(k, 2)``, the start first and the goal last.
        times: Absolute time at each track point ``(k,)``.
    """

    theta0: float
    time: float
    points: np.ndarray
    times: np.ndarray


@dataclass(frozen=True, eq=False)
class Fan:
    """A fan of extremals integrated to the horizon and each one's closest approach.

    Attributes:
        theta0: Initial headings ``(n,)``.
        arrival: Time of each track's closest approach to the goal, from ``t0``, s.
        miss: Signed distance of that approach (positive: goal on the track's left), m.
        points: Tracks at the step times ``(steps + 1, n, 2)``.
        times: The step times ``(steps + 1,)``.
    """

    theta0: np.ndarray
    arrival: np.ndarray
    miss: np.ndarray
    points: np.ndarray
    times: np.ndarray


def _rhs(current: CurrentField, s: np.ndarray, t: float, speed: float, z: float) -> np.ndarray:
    """``(ẋ, ẏ, θ̇)`` of states ``s`` ``(n, 3)`` at time ``t``."""
    n = len(s)
    pts = np.empty((5, n, 3))
    pts[..., :2] = s[None, :, :2] + _STENCIL[:, None]
    pts[..., 2] = z
    c = np.asarray(current.sample(pts.reshape(-1, 3), t), dtype=float).reshape(5, n, 3)
    h2 = 2.0 * GRADIENT_STEP
    ux, vx = (c[1, :, 0] - c[2, :, 0]) / h2, (c[1, :, 1] - c[2, :, 1]) / h2
    uy, vy = (c[3, :, 0] - c[4, :, 0]) / h2, (c[3, :, 1] - c[4, :, 1]) / h2
    sn, cs = np.sin(s[:, 2]), np.cos(s[:, 2])
    out = np.empty_like(s)
    out[:, 0] = speed * cs + c[0, :, 0]
    out[:, 1] = speed * sn + c[0, :, 1]
    # Zermelo's navigation law
    out[:, 2] = sn * sn * vx + sn * cs * (ux - vy) - cs * cs * uy
    return out


def _step_times(current: CurrentField, t0: float, horizon: float, step: float) -> np.ndarray:
    """A regular grid of ``step`` over ``[t0, t0 + horizon]`` cut at every snapshot change."""
    grid = t0 + np.arange(0.0, horizon + step, step)
    if current.time_variation is TimeVariation.PIECEWISE and current.n_snapshots > 1:
        starts = np.array([current.snapshot_start(k) for k in range(1, current.n_snapshots)])
        grid = np.concatenate([grid, starts[(starts > t0) & (starts < grid[-1])]])
    return np.unique(grid)


def fan(current: CurrentField, start: np.ndarray, goal: np.ndarray, speed: float,
        theta0: np.ndarray, *, t0: float = 0.0, horizon: float, step: float = 4.0) -> Fan:
    """Integrate the extremals of initial headings ``theta0`` and find each one's approach."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    th = np.asarray(theta0, dtype=float).reshape(-1)
    n, z, b = len(th), float(start[2]), goal[:2]
    times = _step_times(current, t0, horizon, step)
    s = np.column_stack([np.full(n, start[0]), np.full(n, start[1]), th])
    pts = np.empty((len(times), n, 2))
    vel = np.empty((len(times), n, 2))
    k1 = _rhs(current, s, times[0] + _EPS, speed, z)
    pts[0], vel[0] = s[:, :2], k1[:, :2]
    for i, (ta, tb) in enumerate(zip(times[:-1], times[1:], strict=True)):
        h = tb - ta
        k2 = _rhs(current, s + 0.5 * h * k1, ta + 0.5 * h, speed, z)
        k3 = _rhs(current, s + 0.5 * h * k2, ta + 0.5 * h, speed, z)
        k4 = _rhs(current, s + h * k3, tb - _EPS * h, speed, z)
        s = s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        # the velocity at a step's end, as the next step starts it (the Hermite pieces
        # below then match the track; a snapshot change only moves the velocity's kink)
        k1 = _rhs(current, s, tb + _EPS, speed, z)
        pts[i + 1], vel[i + 1] = s[:, :2], k1[:, :2]
    arrival, miss = _closest_approach(pts, vel, times, b)
    return Fan(theta0=th, arrival=arrival - t0, miss=miss, points=pts, times=times)


def _closest_approach(pts: np.ndarray, vel: np.ndarray, times: np.ndarray, b: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Time and signed distance of each track's closest approach to ``b`` (cubic Hermite)."""
    n = pts.shape[1]
    cols = np.arange(n)
    j = np.linalg.norm(pts - b, axis=-1).argmin(axis=0)
    tau = np.linspace(0.0, 1.0, _SUBSTEPS + 1)[:, None, None]
    h00, h10 = 2 * tau**3 - 3 * tau**2 + 1, tau**3 - 2 * tau**2 + tau
    h01, h11 = -2 * tau**3 + 3 * tau**2, tau**3 - tau**2
    best = np.full(n, np.inf)
    when = np.full(n, np.nan)
    miss = np.full(n, np.nan)
    for k0 in (np.clip(j - 1, 0, len(times) - 2), np.clip(j, 0, len(times) - 2)):
        h = (times[k0 + 1] - times[k0])[:, None]
        p0, p1, d0, d1 = pts[k0, cols], pts[k0 + 1, cols], vel[k0, cols], vel[k0 + 1, cols]
        q = h00 * p0 + h10 * h * d0 + h01 * p1 + h11 * h * d1
        dq = (6 * (tau**2 - tau) * (p0 - p1) / h + (3 * tau**2 - 4 * tau + 1) * d0
              + (3 * tau**2 - 2 * tau) * d1)
        dist = np.linalg.norm(q - b, axis=-1)
        m = dist.argmin(axis=0)
        # a parabola through the three samples around the minimum of the squared distance
        lo, hi = np.maximum(m - 1, 0), np.minimum(m + 1, _SUBSTEPS)
        f0, f1, f2 = dist[lo, cols] ** 2, dist[m, cols] ** 2, dist[hi, cols] ** 2
        den = f0 - 2 * f1 + f2
        shift = np.where((den > 0) & (lo < m) & (m < hi), 0.5 * (f0 - f2) / np.where(
            den > 0, den, 1.0), 0.0)
        frac = (m + shift) / _SUBSTEPS
        d = np.sqrt(np.maximum(f1 - 0.5 * den * shift**2, 0.0))
        qm, dqm = q[m, cols], dq[m, cols]
        side = np.sign(dqm[:, 0] * (b[1] - qm[:, 1]) - dqm[:, 1] * (b[0] - qm[:, 0]))
        better = d < best
        best = np.where(better, d, best)
        when = np.where(better, times[k0] + frac * h[:, 0], when)
        miss = np.where(better, side * d, miss)
    return when, miss


def extremals(current: CurrentField, start: object, goal: object, speed: float, *,
              t0: float = 0.0, horizon: float | None = None, step: float = 4.0,
              n_fan: int = 181, span: float = math.radians(150.0), rounds: int = 16,
              sub: int = 8, tol: float = 0.05) -> list[Extremal]:
    """Every Zermelo extremal from ``start`` that passes within ``tol`` m of ``goal``.

    Args:
        current: The current (read at the start's depth).
        start: ``(x, y, z)``; the track stays at depth ``z``.
        goal: ``(x, y, z)`` at the same depth.
        speed: Water speed ``V``, m/s, faster than the current.
        t0: Start time, s.
        horizon: Longest travel time searched (default: twice the still-water time), s.
        step: RK4 step, s (cut at snapshot changes).
        n_fan: Headings of the first fan, spread over ``bearing ± span``.
        span: Half-width of the first fan around the bearing of the goal, rad.
        rounds: Most narrowing rounds; each one divides a bracket into ``sub`` parts, until
            both its ends pass within ``tol`` of the goal.
        sub: Parts per bracket and round.
        tol: Largest miss of the goal at either end of a final bracket, m.

    Returns:
        The extremals, fastest first.

    Raises:
        ConfigError: For ends at different depths or a non-positive setting.
    """
    a, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    if a.shape != (3,) or b.shape != (3,) or a[2] != b[2]:
        raise ConfigError("goal", "shooting needs start and goal (x, y, z) at one depth")
    for name, value in (("speed", speed), ("step", step), ("tol", tol)):
        if not value > 0:
            raise ConfigError(name, f"must be > 0, got {value}")
    d = b[:2] - a[:2]
    horizon = 2.0 * float(np.hypot(*d)) / speed if horizon is None else float(horizon)
    bearing = math.atan2(d[1], d[0])

    def shoot(theta: np.ndarray) -> Fan:
        return fan(current, a, b, speed, theta, t0=t0, horizon=horizon, step=step)

    first = shoot(bearing + np.linspace(-span, span, n_fan))
    live = _sign_changes(first.theta0, first.miss)
    done = []
    for _ in range(rounds):
        done += [br for br in live if max(abs(br[1]), abs(br[2])) <= tol]
        live = [br for br in live if max(abs(br[1]), abs(br[2])) > tol]
        if not live:
            break
        grid = np.concatenate([np.linspace(lo, hi, sub + 1) for (lo, hi), _, _ in live])
        miss = shoot(grid).miss
        # every sign change is kept: one may be a jump of the miss (a fold of the fan,
        # whose miss does not shrink) next to the root, which the tolerance tells apart
        live = [br for k in range(len(live))
                for br in _sign_changes(grid[k * (sub + 1):(k + 1) * (sub + 1)],
                                       miss[k * (sub + 1):(k + 1) * (sub + 1)])[:MAX_SPLIT]]
    done += [br for br in live if max(abs(br[1]), abs(br[2])) <= tol]
    if not done:
        return []
    brackets = [br for br, _, _ in done]
    ends = shoot(np.array([v for br in brackets for v in br]))
    out = []
    for i in range(len(brackets)):
        m0, m1 = ends.miss[2 * i], ends.miss[2 * i + 1]
        w = m0 / (m0 - m1) if m0 != m1 else 0.0
        t_arr = float(ends.arrival[2 * i] + w * (ends.arrival[2 * i + 1] - ends.arrival[2 * i]))
        keep = ends.times < t0 + t_arr
        # the two ends' tracks blended as their misses are: through the goal to second order
        track = (1 - w) * ends.points[keep, 2 * i] + w * ends.points[keep, 2 * i + 1]
        points = np.vstack([track, b[None, :2]])
        times = np.append(ends.times[keep], t0 + t_arr)
        theta = float(brackets[i][0] + w * (brackets[i][1] - brackets[i][0]))
        out.append(Extremal(theta0=theta, time=t_arr, points=points, times=times))
    return sorted(out, key=lambda e: e.time)


def _sign_changes(theta: np.ndarray, miss: np.ndarray
                  ) -> list[tuple[tuple[float, float], float, float]]:
    """``((θ_i, θ_i+1), miss_i, miss_i+1)`` where the miss changes sign.

    A heading that hits the goal exactly is a bracket of its own, ``(θ_i, θ_i)``.
    """
    ok = np.isfinite(miss[:-1]) & np.isfinite(miss[1:])
    change = np.nonzero(ok & (np.sign(miss[:-1]) * np.sign(miss[1:]) < 0))[0]
    out = [(int(i), (float(theta[i]), float(theta[i + 1])), float(miss[i]), float(miss[i + 1]))
           for i in change]
    out += [(int(i), (float(theta[i]), float(theta[i])), 0.0, 0.0)
            for i in np.nonzero(miss == 0.0)[0]]
    return [b[1:] for b in sorted(out)]
