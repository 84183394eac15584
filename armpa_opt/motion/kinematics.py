"""Along-path kinematics and travel time in a current (6-10 ... 6-13, SPEC 3.2).

Two named models turn the current ``c`` met on a path segment with unit
tangent ``t̂`` into an along-track ground speed ``v_g``:

* ``crab`` (default, physical): the vehicle keeps its water speed ``|υ|`` and
  crabs to cancel the cross-track current,
  ``v_g = c·t̂ + sqrt(|υ|² − |c − (c·t̂) t̂|²)``; the segment is infeasible when
  the root is imaginary or ``v_g`` is not positive;
* ``book``: the body axis lies along the tangent and the current simply adds,
  ``v_g = |υ| + c·t̂``.

Travel time integrates ``dt/ds = 1/v_g`` along the chords between the samples
to second order (SPEC 6.1), by the midpoint rule in space and time: a steady
field is read at each segment midpoint ``p_{k+½}`` (one call for the whole
population); a continuously varying one at ``p_{k+½}`` when it is reached,
``dt_k = ds_k / v_g(p_{k+½}, t_k + dt_k/2)`` (a fixed point over the population);
a piecewise-constant one in the snapshot in force when the segment is entered,
the segment cut where a snapshot change falls inside it and each piece flown in
its own snapshot (a vortex field by a compiled kernel, the numpy code the
reference).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.world.current import CurrentField, TimeVariation

KinematicsModel = Literal["crab", "book"]
MODELS: tuple[str, ...] = ("crab", "book")

MIN_GROUND_FRACTION = 0.05
"""Ground speed floor (fraction of ``|υ|``) used to keep times finite where
the current is too strong; such segments are flagged infeasible."""


@dataclass(frozen=True)
class Kinematics:
    """Kinematic profile of sampled paths (leading axis: population).

    Attributes:
        ds: Segment lengths ``(pop, m-1)``.
        tangent: Unit segment tangents ``(pop, m-1, 3)``.
        times: Time at each sample ``(pop, m)`` (absolute, from mission start).
        ground_speed: Along-track ground speed per segment ``(pop, m-1)``.
        surge: Along-track water speed ``u`` per segment ``(pop, m-1)``.
        sway: Lateral (horizontal cross-track) current to reject ``v`` ``(pop, m-1)``.
        cross_current: Full cross-track current magnitude ``(pop, m-1)``.
        heading: Track heading ``ψ`` per segment (rad, from east) ``(pop, m-1)``.
        pitch: Track pitch ``θ`` per segment (rad, positive climbing) ``(pop, m-1)``.
        yaw_rate: Heading change rate at interior samples (rad/s) ``(pop, m-2)``.
        infeasible: Segments the vehicle cannot make good ``(pop, m-1)``.
    """

    ds: np.ndarray
    tangent: np.ndarray
    times: np.ndarray
    ground_speed: np.ndarray
    surge: np.ndarray
    sway: np.ndarray
    cross_current: np.ndarray
    heading: np.ndarray
    pitch: np.ndarray
    yaw_rate: np.ndarray
    infeasible: np.ndarray

    @property
    def duration(self) -> np.ndarray:
        """Travel time ``T_℘`` of each path ``(pop,)``."""
        return self.times[:, -1] - self.times[:, 0]

    @property
    def length(self) -> np.ndarray:
        """Path length ``L_℘`` of each path ``(pop,)`` (6-13)."""
        return self.ds.sum(axis=1)


def ground_speed(
    c: np.ndarray, tangent: np.ndarray, speed: float, model: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Ground speed, surge, cross-track current and feasibility for one model.

    Args:
        c: Current vectors ``(..., 3)``.
        tangent: Unit tangents ``(..., 3)``.
        speed: Water-referenced speed ``|υ|``.
        model: ``"crab"`` or ``"book"``.

    Returns:
        ``(v_g, surge, cross, feasible)``, each of shape ``c.shape[:-1]``.
    """
    along = np.sum(c * tangent, axis=-1)
    cross2 = np.maximum(np.sum(c * c, axis=-1) - along**2, 0.0)
    cross = np.sqrt(cross2)
    if model == "crab":
        disc = speed**2 - cross2
        surge = np.sqrt(np.maximum(disc, 0.0))
        vg = along + surge
        feasible = (disc > 0.0) & (vg > MIN_GROUND_FRACTION * speed)
    elif model == "book":
        surge = np.full_like(along, speed)
        vg = speed + along
        feasible = vg > MIN_GROUND_FRACTION * speed
    else:
        raise ConfigError("kinematics", f"must be one of {MODELS}, got {model!r}")
    return vg, surge, cross, feasible


def march(
    points: np.ndarray,
    current: CurrentField,
    t0: float,
    speed: float,
    model: str = "crab",
    *,
    compiled: bool = True,
) -> Kinematics:
    """Integrate travel time and kinematic profiles along sampled paths.

    Args:
        points: Sample points ``(pop, m, 3)`` (or ``(m, 3)`` for one path).
        current: The current field; how it varies in time
            (:class:`~armpa_opt.world.current.TimeVariation`) decides the integration.
        t0: Time at the first sample.
        speed: Water-referenced speed ``|υ|``.
        model: Kinematics model, ``"crab"`` or ``"book"``.
        compiled: March a vortex field's snapshots with the compiled kernel where it
            is available (the same rule; ``False``: the numpy reference).
    """
    if model not in MODELS:
        raise ConfigError("kinematics", f"must be one of {MODELS}, got {model!r}")
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 2:
        pts = pts[None]
    pop, m, _ = pts.shape
    d = np.diff(pts, axis=1)
    ds = np.linalg.norm(d, axis=-1)
    tangent = d / np.maximum(ds, 1e-12)[..., None]
    mid = 0.5 * (pts[:, 1:] + pts[:, :-1])
    floor = MIN_GROUND_FRACTION * speed
    times = np.empty((pop, m))
    times[:, 0] = t0
    variation = current.time_variation
    if variation is TimeVariation.STEADY:
        c = np.asarray(current.sample(mid, t0), dtype=float)
        vg, surge, cross, ok = ground_speed(c, tangent, speed, model)
        # (6-13) T = sum ds / v_g with the floor where the vehicle cannot make way
        times[:, 1:] = t0 + np.cumsum(ds / np.where(ok, np.maximum(vg, floor), floor), axis=1)
    elif variation is TimeVariation.PIECEWISE and current.n_snapshots > 1:
        fast = _compiled_vortex_march(current, pts, t0, speed, model, floor) if compiled else None
        if fast is None:
            c, vg, surge, cross, ok = _march_piecewise(current, mid, tangent, ds, times, t0,
                                                       speed, model, floor, pts)
        else:
            times[:], c, ok_cut = fast
            vg, surge, cross, ok = ground_speed(c, tangent, speed, model)
            ok &= ok_cut
    elif variation is TimeVariation.PIECEWISE:
        c = np.asarray(current.sample(mid, t0), dtype=float)
        vg, surge, cross, ok = ground_speed(c, tangent, speed, model)
        times[:, 1:] = t0 + np.cumsum(ds / np.where(ok, np.maximum(vg, floor), floor), axis=1)
    else:
        c, vg, surge, cross, ok = _march_continuous(current, mid, tangent, ds, times, t0,
                                                    speed, model, floor)
    # lateral current in the horizontal plane: component along the left normal
    horiz = np.hypot(tangent[..., 0], tangent[..., 1])
    nx = -tangent[..., 1] / np.maximum(horiz, 1e-12)
    ny = tangent[..., 0] / np.maximum(horiz, 1e-12)
    sway = c[..., 0] * nx + c[..., 1] * ny
    # (6-10) heading and pitch of each segment
    heading = np.arctan2(d[..., 1], d[..., 0])
    pitch = np.arctan2(-d[..., 2], np.hypot(d[..., 0], d[..., 1]))
    dpsi = np.angle(np.exp(1j * np.diff(heading, axis=1)))
    dt = np.diff(times, axis=1)
    dt_node = 0.5 * (dt[:, 1:] + dt[:, :-1])
    yaw_rate = dpsi / np.maximum(dt_node, 1e-9)
    return Kinematics(
        ds=ds,
        tangent=tangent,
        times=times,
        ground_speed=vg,
        surge=surge,
        sway=sway,
        cross_current=cross,
        heading=heading,
        pitch=pitch,
        yaw_rate=yaw_rate,
        infeasible=~ok,
    )


def _compiled_vortex_march(current, pts, t0, speed, model, floor):
    """``(times, c, ok)`` of a vortex field's march by the compiled kernel, or None.

    The numpy march of a piecewise field pays Python per snapshot change (a flight's
    single path meets several); the kernel runs the same rule path by path.
    """
    from armpa_opt.world import _kernels as K
    from armpa_opt.world.current import VortexCurrent

    if type(current) is not VortexCurrent or not K.enabled():
        return None
    from armpa_opt.motion._marchkernel import march_vortex

    tab = K.cached_vortex_tables(current)
    return march_vortex(K.frozen(pts), float(t0), float(speed), model == "crab", float(floor),
                        *tab)


def _speed_step(c, tangent, speed, model, floor):
    """``(step, ok)``: the ground speed a segment is marched at (the floor where it fails)."""
    vg, _, _, ok = ground_speed(c, tangent, speed, model)
    return np.where(ok, np.maximum(vg, floor), floor), ok


def _snapshot_tables(current) -> tuple[np.ndarray, np.ndarray]:
    """``(probe, next_start)`` per snapshot: a time inside it, and when the next one begins."""
    last = current.n_snapshots - 1
    probe = np.array([current.snapshot_time(j) for j in range(last + 1)])
    nxt = np.array([current.snapshot_start(j) for j in range(1, last + 1)] + [np.inf])
    return probe, nxt


def _split_time(current, pts, tangent, ds, t_in, speed, model, floor, tables):
    """Time to fly segments ``pts[:, 0] → pts[:, 1]`` entered at ``t_in``, snapshot changes inside.

    Each piece between two snapshot changes is flown at the ground speed at its own
    midpoint in the snapshot in force there (found with one correction: the piece's
    length from the speed at the segment's remaining midpoint, then from the speed at
    that piece's midpoint). The same rule, step by step, as the compiled kernel.

    Returns:
        ``(dt, ok)`` per segment (``ok``: every piece could be made good).
    """
    n = len(ds)
    sigma = np.zeros(n)  # distance flown along the segment
    t = np.array(t_in, dtype=float)
    ks = np.asarray(current.snapshot_index(t), dtype=np.int64).reshape(n)
    ok = np.ones(n, dtype=bool)
    live = np.ones(n, dtype=bool)
    last = current.n_snapshots - 1
    probe_of, start_of = tables
    for _ in range(last + 2):
        if not live.any():
            break
        i = np.nonzero(live)[0]
        probe, t_switch = probe_of[ks[i]], start_of[ks[i]]
        rem = ds[i] - sigma[i]
        frac = (sigma[i] + 0.5 * rem) / np.maximum(ds[i], 1e-300)
        p = pts[i, 0] + frac[:, None] * (pts[i, 1] - pts[i, 0])
        step, ok_a = _speed_step(current.sample(p, probe), tangent[i], speed, model, floor)
        dt = rem / step
        ends = (t[i] + dt <= t_switch) | (ks[i] >= last)
        # pieces that end before the next snapshot: done
        e = i[ends]
        t[e] += dt[ends]
        ok[e] &= ok_a[ends]
        live[e] = False
        # pieces cut by a snapshot change: flown up to it at the speed of their own midpoint
        cut = ~ends
        j = i[cut]
        if j.size:
            span = np.maximum(t_switch[cut] - t[j], 0.0)
            s1 = np.minimum(span * step[cut], rem[cut])
            frac = (sigma[j] + 0.5 * s1) / np.maximum(ds[j], 1e-300)
            p = pts[j, 0] + frac[:, None] * (pts[j, 1] - pts[j, 0])
            step1, ok1 = _speed_step(current.sample(p, probe[cut]), tangent[j], speed, model,
                                     floor)
            s1 = span * step1
            # (a corrected speed that finishes the segment before the change ends it there)
            whole = s1 >= rem[cut]
            ok[j] &= ok1
            sigma[j] = np.where(whole, ds[j], sigma[j] + s1)
            t[j] = t_switch[cut]
            ks[j] += 1
            live[j[whole]] = False
    return t - t_in, ok


def _march_piecewise(current, mid, tangent, ds, times, t0, speed, model, floor, pts):
    """Times (filled into ``times``) in a field that is constant between snapshots.

    A segment is flown at the ground speed at its midpoint in the snapshot in force
    when it is entered, unless a snapshot change falls inside it: then it is cut
    there, and each piece is flown at the speed of its own midpoint in its own
    snapshot (:func:`_split_time`). Guess the entry times, evaluate the whole
    population in one call, re-march, and repeat until no segment changes snapshot;
    the result equals the segment-by-segment march.
    """
    pop = ds.shape[0]
    guess = np.concatenate(
        [np.zeros((pop, 1)), np.cumsum(ds / speed, axis=1)[:, :-1]], axis=1
    ) + t0
    tables = _snapshot_tables(current)
    for _ in range(current.n_snapshots + 2):
        c = np.asarray(current.sample(mid, guess), dtype=float)
        vg, surge, cross, ok = ground_speed(c, tangent, speed, model)
        dt = ds / np.where(ok, np.maximum(vg, floor), floor)
        done = np.zeros(ds.shape, dtype=bool)
        while True:
            times[:, 1:] = t0 + np.cumsum(dt, axis=1)
            entry = times[:, :-1]
            kin = np.asarray(current.snapshot_index(entry), dtype=np.int64)
            t_switch = tables[1][kin]
            cut = (entry + dt > t_switch) & ~done
            rows = np.nonzero(cut.any(axis=1))[0]
            if rows.size == 0:
                break
            cols = np.argmax(cut[rows], axis=1)  # the first cut segment of each path
            seg = np.stack([pts[rows, cols], pts[rows, cols + 1]], axis=1)
            dts, oks = _split_time(current, seg, tangent[rows, cols], ds[rows, cols],
                                   entry[rows, cols], speed, model, floor, tables)
            dt[rows, cols] = dts
            ok[rows, cols] &= oks
            done[rows, cols] = True
        if np.array_equal(current.snapshot_index(entry), current.snapshot_index(guess)):
            break
        guess = entry.copy()
    return c, vg, surge, cross, ok


CONTINUOUS_TOL = 1e-12
"""Relative change of every segment time at which the mid-time fixed point has converged."""
CONTINUOUS_ITER = 60
"""Most sweeps of the mid-time fixed point over the whole population."""


def _march_continuous(current, mid, tangent, ds, times, t0, speed, model, floor):
    """Times (filled into ``times``) in a field that varies continuously in time.

    Each segment is flown at the ground speed at its midpoint at the time that
    midpoint is reached, ``dt_k = ds_k / v_g(p_{k+½}, t_k + dt_k/2)`` (the midpoint rule
    in space and time, second order). The implicit equations are solved as one fixed
    point for all segments of the population at once: guess every time, evaluate the
    whole population in one call, re-march, repeat until no segment time changes by
    more than :data:`CONTINUOUS_TOL` (each sweep contracts by about ``T·|∂c/∂t|/|υ|``).
    """
    dt = ds / speed
    for _ in range(CONTINUOUS_ITER):
        entry = np.concatenate([np.full((ds.shape[0], 1), t0), t0 + np.cumsum(dt, axis=1)[:, :-1]],
                               axis=1)
        c = np.asarray(current.sample(mid, entry + 0.5 * dt), dtype=float)
        vg, surge, cross, ok = ground_speed(c, tangent, speed, model)
        new = ds / np.where(ok, np.maximum(vg, floor), floor)
        change = np.max(np.abs(new - dt) / np.maximum(new, 1e-300), initial=0.0)
        dt = new
        if change <= CONTINUOUS_TOL:
            break
    times[:, 1:] = t0 + np.cumsum(dt, axis=1)
    return c, vg, surge, cross, ok
