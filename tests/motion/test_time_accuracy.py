"""The time a path is judged by is the time a vehicle flying it takes (SPEC 6.1).

Independent oracles: closed-form minimum times in spatially uniform currents that
vary in time, and a converged fine integration (RK4 on sub-steps, snapshot
changes hit exactly) along the same sampled path. The march must agree with the
fine integration to 1e-4 relative on any path, and no path may beat the
closed-form minimum.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from armpa_opt.motion.cost import reference_cost
from armpa_opt.motion.kinematics import MIN_GROUND_FRACTION, ground_speed, march
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.world import Vehicle, VortexCurrent
from armpa_opt.world.current import CurrentField, TimeVariation

V = 2.5
REL = 1e-4


# ------------------------------------------------------------------ the oracle
def fine_time(current, pts, t0: float, speed: float = V, model: str = "crab",
              h: float = 5.0) -> float:
    """Travel time along the polyline ``pts`` (m, 3) from ``t0``.

    Along every chord ``dt/ds = 1 / v_g(x(s), t)`` is integrated with classic RK4 on
    sub-steps of at most ``h`` metres; a sub-step that would cross a snapshot change
    of a piecewise field is cut where the time reaches it (bisection on the step),
    so the change is hit exactly. Shares nothing with the march but ``ground_speed``.
    """
    t = float(t0)
    piecewise = current.time_variation is TimeVariation.PIECEWISE and current.n_snapshots > 1
    floor = MIN_GROUND_FRACTION * speed
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        d = b - a
        length = float(np.linalg.norm(d))
        if length == 0.0:
            continue
        tau = d / length

        def rate(s, tt, k, a=a, tau=tau):
            tq = current.snapshot_time(k) if k is not None else tt
            c = current.sample((a + s * tau)[None], np.array([tq]))
            vg, _, _, ok = ground_speed(c, tau[None], speed, model)
            return 1.0 / (max(vg[0], floor) if ok[0] else floor)

        s = 0.0
        hs = length / max(int(np.ceil(length / h)), 1)
        while s < length - 1e-9:
            k = int(current.snapshot_index(t)) if piecewise else None
            last = k is None or k + 1 >= current.n_snapshots
            t_switch = np.inf if last else current.snapshot_start(k + 1)

            def rk4(step, s=s, t=t, k=k, rate=rate):
                k1 = rate(s, t, k)
                k2 = rate(s + step / 2, t + step / 2 * k1, k)
                k3 = rate(s + step / 2, t + step / 2 * k2, k)
                k4 = rate(s + step, t + step * k3, k)
                return t + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

            step = min(hs, length - s)
            t_next = rk4(step)
            if t_next > t_switch:
                lo, hi = 0.0, step
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if rk4(mid) > t_switch else (mid, hi)
                s += lo
                t = t_switch
                if int(current.snapshot_index(t)) == k:  # rounding: step into the next one
                    t = float(np.nextafter(t_switch, np.inf))
                continue
            s += step
            t = t_next
    return t - t0


# ------------------------------------------------------------------ test fields
@dataclass(frozen=True)
class TurningCurrent(CurrentField):
    """Spatially uniform, of speed ``s``, turning at ``omega`` rad/s: ``s(cos ωt, sin ωt)``."""

    time_variation = TimeVariation.CONTINUOUS
    s: float = 1.0
    omega: float = 2 * np.pi / 3000

    def _velocity(self, pts, t):
        out = np.zeros(pts.shape)
        out[..., 0] = self.s * np.cos(self.omega * t)
        out[..., 1] = self.s * np.sin(self.omega * t)
        return out

    def drift(self, t0, t1):
        """``∫ w dt`` over ``[t0, t1]`` (closed form)."""
        w = self.omega
        return np.array([self.s * (np.sin(w * t1) - np.sin(w * t0)) / w,
                         -self.s * (np.cos(w * t1) - np.cos(w * t0)) / w, 0.0])


@dataclass(frozen=True)
class LinearInTime(CurrentField):
    """Spatially uniform, ``u = a + b·t``, ``v = c`` (linear in time)."""

    time_variation = TimeVariation.CONTINUOUS
    a: float = -0.6
    b: float = 8e-4
    c: float = 0.3

    def _velocity(self, pts, t):
        out = np.zeros(pts.shape)
        out[..., 0] = self.a + self.b * t
        out[..., 1] = self.c
        return out

    def drift(self, t0, t1):
        return np.array([self.a * (t1 - t0) + 0.5 * self.b * (t1**2 - t0**2),
                         self.c * (t1 - t0), 0.0])


@dataclass(frozen=True)
class FourierCurrent(CurrentField):
    """A random smooth field varying in space and time: a few travelling waves."""

    time_variation = TimeVariation.CONTINUOUS
    amp: tuple = ()
    kx: tuple = ()
    ky: tuple = ()
    om: tuple = ()
    ph: tuple = ()

    def _velocity(self, pts, t):
        out = np.zeros(pts.shape)
        for i, (a, kx, ky, om, ph) in enumerate(zip(self.amp, self.kx, self.ky, self.om,
                                                     self.ph, strict=True)):
            arg = kx * pts[..., 0] + ky * pts[..., 1] + om * t + ph
            out[..., i % 2] += a * np.sin(arg)
        return out


def minimum_time(field, d: np.ndarray, t0: float, speed: float = V) -> float:
    """First ``T`` with ``|d − W(T)| = V·T`` (the reachable set is a disk of radius V·T
    around the drift ``W(T) = ∫ w dt``): the exact minimum time in a uniform current."""
    def gap(T):
        return np.linalg.norm(d - field.drift(t0, t0 + T)) - speed * T

    grid = np.linspace(0.0, 20 * np.linalg.norm(d) / speed, 4001)[1:]
    vals = np.array([gap(T) for T in grid])
    i = int(np.argmax(vals <= 0))
    assert vals[i] <= 0, "no arrival within the scanned horizon"
    return brentq(gap, grid[i - 1] if i else 1e-9, grid[i], xtol=1e-12, rtol=1e-14)


def optimal_track(field, d, t0, T, m=120):
    """The time-optimal ground track (a straight line through the water) sampled at ``m``."""
    heading = (d - field.drift(t0, t0 + T)) / (V * T)
    ts = np.linspace(0.0, T, m)
    return np.array([V * heading * s + field.drift(t0, t0 + s) for s in ts]) + np.array(
        [0.0, 0.0, 30.0])


# ------------------------------------------------------------------ tests
@pytest.mark.parametrize("field", [TurningCurrent(), TurningCurrent(s=1.4, omega=2e-3),
                                   LinearInTime(), LinearInTime(a=0.8, b=-1e-3, c=-0.5)],
                         ids=["turning", "turning-fast", "linear", "linear-opposed"])
def test_closed_form_time_varying_uniform_current(field):
    d, t0 = np.array([3000.0, 1200.0, 0.0]), 150.0
    T_star = minimum_time(field, d, t0)
    pts = optimal_track(field, d, t0, T_star)
    marched = march(pts, field, t0, V).duration[0]
    fine = fine_time(field, pts, t0)
    assert abs(marched - fine) <= REL * fine
    # the sampled track is a chord polygon of the optimal curve: never faster than T*
    assert fine >= T_star * (1 - 1e-9)
    assert marched >= T_star * (1 - REL)
    assert marched <= T_star * (1 + 1e-3)


def _wavy_paths(rng, a, b, n, m=120):
    u = np.linspace(0.0, 1.0, m)[:, None]
    base = a + u * (b - a)
    normal = np.array([-(b - a)[1], (b - a)[0], 0.0]) / np.linalg.norm((b - a)[:2])
    out = []
    for _ in range(n):
        bend = (rng.normal(0, 400) * np.sin(np.pi * u) + rng.normal(0, 200)
                * np.sin(2 * np.pi * u) + rng.normal(0, 80) * np.sin(5 * np.pi * u))
        dz = rng.uniform(-20, 20) * np.sin(np.pi * u)
        out.append(base + bend * normal + dz * np.array([0, 0, 1.0]))
    return np.stack(out)


@pytest.mark.parametrize("period", [37.0, 200.0, 600.0])
def test_vortex_snapshots_switching_mid_segment(period):
    field = VortexCurrent.random((0, 6000, 0, 6000), update_period=period, horizon=4000,
                                 noise=0.7, speed_max=1.2, seed=11)
    rng = np.random.default_rng(int(period))
    a, b = np.array([500.0, 700, 20]), np.array([5200.0, 4800, 60])
    paths = _wavy_paths(rng, a, b, 3)
    kin = march(paths, field, 95.0, V)
    for row in range(len(paths)):
        fine = fine_time(field, paths[row], 95.0)
        assert abs(kin.duration[row] - fine) <= REL * fine


def test_compiled_cost_cuts_segments_like_the_reference():
    field = VortexCurrent.random((0, 6000, 0, 6000), update_period=23.0, horizon=4000,
                                 noise=0.7, speed_max=1.2, seed=5)
    problem = make_leg_problem((500, 700, 20), (4200, 3800, 60), current=field, t0=11.5)
    rng = np.random.default_rng(2)
    X = problem.lower + rng.random((64, problem.n_var)) * (problem.upper - problem.lower)
    X[0] = problem.straight()
    np.testing.assert_allclose(problem.cost(X), reference_cost(problem, X), rtol=1e-9)


def test_piecewise_march_changes_snapshot_exactly_where_it_falls():
    """One segment with a switch inside: each piece at its own snapshot's speed."""
    from armpa_opt.world import UniformCurrent

    @dataclass(frozen=True, eq=False)
    class Step(CurrentField):
        time_variation = TimeVariation.PIECEWISE
        before: float = 1.0
        after: float = -1.0
        at: float = 100.0

        @property
        def n_snapshots(self):
            return 2

        def snapshot_index(self, t):
            k = (np.asarray(t, dtype=float) >= self.at).astype(np.int64)
            return int(k) if k.ndim == 0 else k

        def snapshot_start(self, k):
            return self.at * k

        def _velocity(self, pts, t):
            u = np.where(np.asarray(t) >= self.at, self.after, self.before)
            return np.stack([u, 0 * u, 0 * u], axis=-1) * np.ones(pts.shape)

    assert UniformCurrent  # (the still field as a contrast below)
    pts = np.array([[0.0, 0, 0], [1000.0, 0, 0]])  # one segment of 1000 m
    # 100 s at 3.5 m/s = 350 m, then 650 m at 1.5 m/s = 433.33 s
    exact = 100.0 + 650.0 / 1.5
    assert march(pts, Step(), 0.0, V).duration[0] == pytest.approx(exact, rel=1e-12)
    assert fine_time(Step(), pts, 0.0) == pytest.approx(exact, rel=1e-9)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), t0=st.floats(0.0, 5000.0))
def test_property_random_paths_in_random_smooth_time_varying_fields(seed, t0):
    rng = np.random.default_rng(seed)
    n = 4
    field = FourierCurrent(
        amp=tuple(rng.uniform(0.1, 0.35, n)), kx=tuple(rng.normal(0, 2e-3, n)),
        ky=tuple(rng.normal(0, 2e-3, n)), om=tuple(rng.normal(0, 3e-3, n)),
        ph=tuple(rng.uniform(0, 2 * np.pi, n)))
    a = rng.uniform(0, 1000, 3) * [1, 1, 0.05]
    b = a + np.append(rng.uniform(-3000, 3000, 2), rng.uniform(-10, 10))
    if np.linalg.norm(b - a) < 500:
        b = a + np.array([2000.0, 0, 0])
    paths = _wavy_paths(rng, a, b, 2)
    kin = march(paths, field, t0, V)
    for row in range(len(paths)):
        fine = fine_time(field, paths[row], t0)
        assert abs(kin.duration[row] - fine) <= REL * fine


def test_a_solver_cannot_beat_the_closed_form_minimum():
    """The lesson that started this: DE exploited the old march's error by 1.26 %."""
    from armpa_opt import solve_leg

    field = TurningCurrent()
    start, goal, t0 = np.array([0.0, 0, 30]), np.array([3000.0, 1200, 30]), 150.0
    T_star = minimum_time(field, goal - start, t0)
    problem = make_leg_problem(start, goal, current=field, t0=t0, vehicle=Vehicle.point(V))
    res = solve_leg(problem, solver="de", seed=3, iterations=60)
    T = res.solution.duration
    assert T >= T_star * (1 - REL)
    assert T <= T_star * 1.01
    pts = res.solution.points
    assert abs(T - fine_time(field, pts, t0)) <= REL * T



@pytest.mark.parametrize("kind", ["gridded", "forecast-varying", "forecast-frozen"])
def test_compiled_cost_in_a_gridded_current_equals_the_reference(kind):
    """The fused kernel's mid-time fixed point against the numpy march, to 1e-9."""
    from armpa_opt.world.current import ForecastCurrent
    from armpa_opt.world.gridded import open_current, synthetic_pair

    _, truth = synthetic_pair((0.0, 8000.0, 0.0, 8000.0), depths=(0.0, 50.0, 100.0),
                              times=tuple(range(0, 10_801, 1800)), seed=2, n=20)
    field = open_current(truth)
    if kind != "gridded":
        field = ForecastCurrent(base=field, base_time=900.0, bias=np.array([0.05, -0.02, 0.0]),
                                sites=np.array([[2500.0, 2000.0, 30.0]]),
                                residuals=np.array([[0.1, 0.05, 0.0]]),
                                frozen=kind == "forecast-frozen")
    problem = make_leg_problem((600, 700, 20), (3600, 1500, 60), current=field, t0=250.0)
    rng = np.random.default_rng(4)
    X = problem.lower + rng.random((48, problem.n_var)) * (problem.upper - problem.lower)
    X[0] = problem.straight()
    np.testing.assert_allclose(problem.cost(X), reference_cost(problem, X), rtol=1e-9)
    # and the time is the fine integration's on the straight leg
    pts = problem.sample(X[:1])[0]
    T = march(pts, field, 250.0, V).duration[0]
    assert abs(T - fine_time(field, pts, 250.0)) <= REL * T


def test_compiled_march_of_a_vortex_field_equals_the_numpy_march():
    field = VortexCurrent.random((0, 6000, 0, 6000), update_period=37.0, horizon=4000,
                                 noise=0.7, speed_max=1.2, seed=9)
    paths = _wavy_paths(np.random.default_rng(3), np.array([500.0, 700, 20]),
                        np.array([5200.0, 4800, 60]), 5)
    a = march(paths, field, 11.0, V)
    b = march(paths, field, 11.0, V, compiled=False)
    for name in ("times", "ground_speed", "surge", "sway", "yaw_rate"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(a.infeasible, b.infeasible)
