"""Legs with two locally time-optimal routes, one on each side of a vortex (``motion_multimodal``).

A field is one 4 km leg in open water at 10 m depth and one Lamb–Oseen vortex
(6-2) placed beside the straight line between the leg's ends. With the
circulation ℑ > 0 (anticlockwise) the current helps a vehicle that passes
the centre on its right-hand side and opposes one that passes on its left;
the centre is moved a distance δ to the helping side, so the straight line
runs through the opposing flow and the helping flow is a detour away. Two
routes are then locally time-optimal: one near the straight line
(*straight side*), one round the far side of the centre (*detour side*), and
δ sets which is faster and by how much. Each field draws from its own seed
the leg's heading, ℑ in [2500, 3800] m²/s, the core radius ℓ in [250, 400] m
(peak current 0.6–1.5 m/s against a vehicle of 2.5 m/s), the centre's place
along the leg, the sense of rotation, and a target for the relative time
difference of the two sides, ``(T_straight − T_detour) / min``:

* ``tied``: within ±0.5 %, the sign alternating with the field index (and
  the current), so either side is the faster in turn;
* ``detour``: the detour side 3–10 % faster (the side a start on the
  straight line does not lead to);
* ``straight``: the straight side 2–6 % faster.

δ is then solved so that the shooting references below meet the target. A
``drifting`` field moves its vortex at 0.1–0.3 m/s (within 30° of the leg's
axis, either way) in snapshots 240 s apart, placed where designed when the
vehicle is halfway (the leg's still-water half time).

**The reference.** Per side, the fastest Zermelo extremal through the goal
(:mod:`armpa_opt.studies.tasks.shooting`); the better route's time is the
smaller. The vehicle is :meth:`Vehicle.point` at 2.5 m/s (no surge, sway or
yaw-rate limit), so the comparison is about the route and every path a
solver can return is a track the reference bounds from below.

**The side** of a path is topological: close the path, seen from the vortex
centre at the time each point is reached, with the chord from its end back
to its start; a winding number of 0 about the centre puts the path on the
chord's side of the centre, that of going round its other side (+1 or −1)
on the other, any other winding is a ``loop`` (:func:`passing_side`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.studies.tasks.base import (
    TASKS,
    CellInput,
    StudyTask,
    check_choices,
    check_levels,
    check_solver_task,
    metric_row,
    solve_cell,
    solver_factors,
)

__all__ = ["CURRENTS", "KINDS", "MultimodalLeg", "VortexLeg", "build_field", "passing_side"]

KINDS: dict[str, tuple[float, float]] = {
    "tied": (-0.005, 0.005),
    "detour": (0.03, 0.10),
    "straight": (-0.06, -0.02),
}
"""Field kind -> range of the target ``(T_straight − T_detour) / min`` (relative)."""
CURRENTS = ("steady", "drifting")
SIDES = ("left", "right")

LEG_LENGTH = 4000.0
DEPTH = 10.0
SPEED = 2.5
CIRCULATION = (2500.0, 3800.0)
"""ℑ, m²/s."""
CORE = (250.0, 400.0)
"""ℓ, m."""
ALONG = (-0.1, 0.1)
"""The centre's place along the leg from its midpoint, fraction of the leg."""
OFFSET = (0.04, 0.44)
"""Range searched for δ, fraction of the leg."""
FIRST_BRACKET = (0.15, 0.34)
"""Where the search for δ starts (it widens to :data:`OFFSET` if need be)."""
DRIFT_SPEED = (0.1, 0.3)
DRIFT_ANGLE = math.radians(30.0)
UPDATE_PERIOD = 240.0
HORIZON = 1.6
"""Longest travel time the shooting searches and the snapshots cover, in still-water times."""
LAMB_OSEEN_PEAK = 0.6381726
"""max over r of (1 − exp(−r²/ℓ²)) ℓ / r: the peak speed is this × ℑ / (2πℓ)."""
REFERENCE = {"step": 4.0, "n_fan": 181}
"""Shooting settings of the reported references (calibration uses coarser ones)."""
CALIBRATION = {"step": 8.0, "n_fan": 121}
GAP_TOL = 5e-4
"""Largest difference of a field's side difference from its target (relative)."""
TRACK_POINTS = 50
"""Points kept of a path or a reference track for the study figures."""


@dataclass(frozen=True, eq=False)
class VortexLeg:
    """A leg and its vortex, as designed (before or after δ is solved).

    Attributes:
        start: Leg start ``(x, y, z)``.
        goal: Leg goal.
        circulation: ℑ, m²/s (sign: sense of rotation, positive anticlockwise).
        core: ℓ, m.
        along: The centre's place along the leg from its midpoint, m.
        offset: δ, the centre's distance from the straight line to the helping side, m.
        drift: The centre's velocity ``(2,)``, m/s (zero: a steady field).
    """

    start: np.ndarray
    goal: np.ndarray
    circulation: float
    core: float
    along: float
    offset: float
    drift: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @property
    def axis(self) -> np.ndarray:
        """Unit vector from start to goal (horizontal)."""
        d = self.goal[:2] - self.start[:2]
        return d / np.linalg.norm(d)

    @property
    def pass_time(self) -> float:
        """When the centre is where designed: halfway at still-water speed, s."""
        return 0.5 * float(np.linalg.norm(self.goal - self.start)) / SPEED

    @property
    def centre(self) -> np.ndarray:
        """The designed centre: on the helping side (right of the leg for ℑ > 0)."""
        e = self.axis
        left = np.array([-e[1], e[0]])
        mid = 0.5 * (self.start[:2] + self.goal[:2])
        return mid + self.along * e - math.copysign(self.offset, self.circulation) * left

    @property
    def drifting(self) -> bool:
        """Whether the vortex moves."""
        return bool(np.any(self.drift != 0.0))

    @property
    def n_snapshots(self) -> int:
        """Snapshots of the current (1 for a steady field)."""
        if not self.drifting:
            return 1
        span = HORIZON * float(np.linalg.norm(self.goal - self.start)) / SPEED
        return int(math.ceil(span / UPDATE_PERIOD)) + 1

    def centre_at(self, t: object) -> np.ndarray:
        """The centre in force at time(s) ``t`` (``(..., 2)``)."""
        tt = np.asarray(t, dtype=float)
        if not self.drifting:
            return np.broadcast_to(self.centre, tt.shape + (2,)).copy()
        k = np.clip(np.floor(tt / UPDATE_PERIOD), 0, self.n_snapshots - 1)
        mid = (k + 0.5) * UPDATE_PERIOD - self.pass_time
        return self.centre + mid[..., None] * self.drift

    def current(self) -> Any:
        """The field: one layer, one vortex per snapshot, no vertical component."""
        from armpa_opt.world.current import VortexCurrent

        k = self.n_snapshots
        centres = self.centre_at(np.arange(k) * UPDATE_PERIOD).reshape(k, 1, 1, 2)
        return VortexCurrent(np.array([DEPTH]), centres, np.full((k, 1, 1), self.circulation),
                             np.full((k, 1, 1), self.core), update_period=UPDATE_PERIOD,
                             gamma=0.0)

    def problem(self) -> Any:
        """The leg problem: open water, the point vehicle, crab kinematics, book spline."""
        from armpa_opt.motion.problem import make_leg_problem
        from armpa_opt.world.vehicle import Vehicle

        return make_leg_problem(self.start, self.goal, current=self.current(),
                                vehicle=Vehicle.point(SPEED), name="multimodal")

    def with_offset(self, offset: float) -> VortexLeg:
        """The same design with δ = ``offset``."""
        from dataclasses import replace

        return replace(self, offset=float(offset))


def passing_side(points: np.ndarray, times: np.ndarray, centre_at: Any) -> str:
    """``left`` or ``right``: which side of the vortex a path goes round.

    ``left`` when the centre stays on the path's right-hand side travelling from its
    start to its end. In the centre's frame (its position at the time each point is
    reached) the path and the chord from its end back to its start make a loop; with
    winding number 0 about the centre the path is on the chord's side, with ±1 (the
    sign of going round the other side) on the other. Returns ``loop`` for a path
    that also turns round the centre.
    """
    p = np.asarray(points, dtype=float)[:, :2]
    q = p - centre_at(np.asarray(times, dtype=float))
    chord = np.linspace(q[-1], q[0], 50)
    loop = np.vstack([q, chord[1:]])
    angle = np.unwrap(np.arctan2(loop[:, 1], loop[:, 0]))
    winding = round((angle[-1] - angle[0]) / (2 * math.pi))
    d = q[-1] - q[0]
    # the centre right of the chord: the chord goes round the left of it, and a path
    # round the right closes with the chord into an anticlockwise loop (+1)
    chord_left = d[0] * (-q[0][1]) - d[1] * (-q[0][0]) < 0
    if winding == 0:
        return "left" if chord_left else "right"
    if winding == (1 if chord_left else -1):
        return "right" if chord_left else "left"
    return "loop"  # a full turn round the centre on top of one side


def _straight_side(leg: VortexLeg) -> str:
    """The side the straight line from start to goal takes (at still-water speed)."""
    s = np.linspace(0.0, 1.0, 200)[:, None]
    pts = leg.start[:2] + s * (leg.goal[:2] - leg.start[:2])
    return passing_side(pts, s[:, 0] * 2.0 * leg.pass_time, leg.centre_at)


@dataclass(frozen=True, eq=False)
class Field:
    """A designed field with its references.

    Attributes:
        name: ``kind/current/index``.
        kind: Field kind (a key of :data:`KINDS`).
        leg: The design, δ solved.
        target_gap: The target of ``(T_straight − T_detour) / min``.
        references: Side -> the fastest extremal on that side.
        straight: The straight line's side.
    """

    name: str
    kind: str
    leg: VortexLeg
    target_gap: float
    references: dict[str, Any]
    straight: str

    @property
    def detour(self) -> str:
        """The side away from the straight line."""
        return "right" if self.straight == "left" else "left"

    @property
    def better(self) -> str:
        """The side of the faster reference."""
        return min(self.references, key=lambda s: self.references[s].time)

    @property
    def best_time(self) -> float:
        """The better route's time, s."""
        return float(self.references[self.better].time)

    @property
    def gap(self) -> float:
        """``(T_straight − T_detour) / min`` of the references."""
        ts, td = self.references[self.straight].time, self.references[self.detour].time
        return (ts - td) / min(ts, td)

    @property
    def peak_current(self) -> float:
        """The vortex's peak speed, m/s."""
        return LAMB_OSEEN_PEAK * abs(self.leg.circulation) / (2 * math.pi * self.leg.core)


def side_references(leg: VortexLeg, settings: dict[str, Any] = REFERENCE) -> dict[str, Any]:
    """Side -> the fastest Zermelo extremal through the goal on that side."""
    from armpa_opt.studies.tasks.shooting import extremals

    horizon = HORIZON * float(np.linalg.norm(leg.goal - leg.start)) / SPEED
    out: dict[str, Any] = {}
    for ex in extremals(leg.current(), leg.start, leg.goal, SPEED, horizon=horizon,
                        **settings):
        side = passing_side(ex.points, ex.times, leg.centre_at)
        if side in SIDES and (side not in out or ex.time < out[side].time):
            out[side] = ex
    return out


def _gap(leg: VortexLeg, straight: str, settings: dict[str, Any]) -> float:
    """``(T_straight − T_detour) / min``; ±1 where a side has no extremal."""
    refs = side_references(leg, settings)
    detour = "right" if straight == "left" else "left"
    if straight not in refs:
        return 1.0
    if detour not in refs:
        return -1.0
    ts, td = refs[straight].time, refs[detour].time
    return (ts - td) / min(ts, td)


def draw_leg(kind: str, current: str, index: int, field_seed: int) -> tuple[VortexLeg, float]:
    """The seeded design of a field (δ not yet solved) and its target gap."""
    rng = np.random.default_rng(np.random.SeedSequence(
        field_seed, spawn_key=(list(KINDS).index(kind), CURRENTS.index(current), int(index))))
    heading = rng.uniform(0.0, 2 * math.pi)
    axis = np.array([math.cos(heading), math.sin(heading)])
    start = np.array([0.0, 0.0, DEPTH])
    goal = np.array([*(LEG_LENGTH * axis), DEPTH])
    circulation = rng.choice([-1.0, 1.0]) * rng.uniform(*CIRCULATION)
    core = rng.uniform(*CORE)
    along = rng.uniform(*ALONG) * LEG_LENGTH
    target = rng.uniform(*KINDS[kind])
    if kind == "tied":  # each side the faster in turn, so ties do not all lean one way
        target = math.copysign(target, (-1) ** (int(index) + CURRENTS.index(current)))
    drift = np.zeros(2)
    speed, angle, sign = rng.uniform(*DRIFT_SPEED), rng.uniform(-1, 1), rng.choice([-1, 1])
    if current == "drifting":
        a = heading + angle * DRIFT_ANGLE
        drift = sign * speed * np.array([math.cos(a), math.sin(a)])
    leg = VortexLeg(start=start, goal=goal, circulation=float(circulation), core=float(core),
                    along=float(along), offset=0.0, drift=drift)
    return leg, float(target)


@lru_cache(maxsize=64)
def build_field(kind: str, current: str, index: int, field_seed: int) -> Field:
    """Design field ``index`` of a kind: draw it, solve δ for its target gap, shoot the references.

    Cached: every cell of the field in a process shares one design.

    Raises:
        ConfigError: For an unknown kind or current.
        InputError: If no δ in the searched range meets the target, or the better
            route leaves the leg's window.
    """
    from scipy.optimize import brentq

    if kind not in KINDS:
        raise ConfigError("kind", f"must be one of {', '.join(KINDS)}, got {kind!r}")
    if current not in CURRENTS:
        raise ConfigError("current", f"must be one of {', '.join(CURRENTS)}, got {current!r}")
    leg, target = draw_leg(kind, current, index, field_seed)
    name = f"{kind}/{current}/{index}"
    # δ moves the centre away from the line along one direction: any δ gives the same side
    straight = _straight_side(leg.with_offset(OFFSET[0] * LEG_LENGTH))

    def miss(frac: float) -> float:
        return _gap(leg.with_offset(frac * LEG_LENGTH), straight, CALIBRATION) - target

    # the gap falls with δ, nearly linearly: bracket the target from a guess inward
    lo, hi = FIRST_BRACKET
    m_lo, m_hi = miss(lo), miss(hi)
    if not m_lo > 0:
        lo, m_lo = OFFSET[0], miss(OFFSET[0])
    if not m_hi < 0:
        hi, m_hi = OFFSET[1], miss(OFFSET[1])
    if not m_lo > 0 > m_hi:
        raise InputError(f"field {name}: no offset in {OFFSET} of the leg gives a side "
                         f"difference of {100 * target:.2f} % (gaps {m_lo + target:+.3f} to "
                         f"{m_hi + target:+.3f})")
    frac = brentq(miss, lo, hi, xtol=2e-4)
    leg = leg.with_offset(frac * LEG_LENGTH)
    refs = side_references(leg)
    if set(refs) != set(SIDES) or _straight_side(leg) != straight:
        raise InputError(f"field {name}: the references found sides {sorted(refs)}")
    out = Field(name=name, kind=kind, leg=leg, target_gap=target, references=refs,
                straight=straight)
    if abs(out.gap - target) > GAP_TOL:  # brentq on a jump of the gap (a lost side)
        raise InputError(f"field {name}: the side difference came out {100 * out.gap:.2f} %, "
                         f"not the target {100 * target:.2f} %")
    xmin, xmax, ymin, ymax = leg.problem().bounds
    track = refs[out.better].points
    if not (np.all((xmin < track[:, 0]) & (track[:, 0] < xmax))
            and np.all((ymin < track[:, 1]) & (track[:, 1] < ymax))):
        raise InputError(f"field {name}: the better route leaves the leg's window")
    return out


def march_check(problem: Any, track: Any) -> float:
    """Relative difference of the march along a reference track and its shooting time."""
    from armpa_opt.motion.cost import evaluate_points

    pts = np.column_stack([track.points, np.full(len(track.points), DEPTH)])[None]
    t = float(evaluate_points(problem, pts).kin.duration[0])
    return (t - track.time) / track.time


def _thin(a: np.ndarray, n: int = TRACK_POINTS) -> list[float]:
    idx = np.unique(np.linspace(0, len(a) - 1, min(n, len(a))).astype(int))
    return [round(float(v), 2) for v in np.asarray(a, dtype=float)[idx]]


def field_facts(f: Field, problem: Any) -> dict[str, Any]:
    """The field's design and references, as a row's columns."""
    refs = f.references
    return {
        "field_name": f.name,
        "circulation": f.leg.circulation, "core": f.leg.core,
        "peak_current": f.peak_current, "offset": f.leg.offset / LEG_LENGTH,
        "drift_speed": float(np.linalg.norm(f.leg.drift)),
        "target_gap_pct": 100 * f.target_gap, "reference_gap_pct": 100 * f.gap,
        "straight": f.straight, "better": f.better, "ref_time": f.best_time,
        "ref_left": float(refs["left"].time), "ref_right": float(refs["right"].time),
        "march_check": max(abs(march_check(problem, refs[s])) for s in SIDES),
        "design": {
            "centre": [float(v) for v in f.leg.centre], "core": f.leg.core,
            "circulation": f.leg.circulation, "drift": [float(v) for v in f.leg.drift],
            "start": [float(v) for v in f.leg.start[:2]],
            "goal": [float(v) for v in f.leg.goal[:2]],
            "bounds": [float(v) for v in problem.bounds],
            "references": {s: {"x": _thin(refs[s].points[:, 0]), "y": _thin(refs[s].points[:, 1]),
                               "time": float(refs[s].time)} for s in SIDES},
        },
    }


@TASKS.register("motion_multimodal")
class MultimodalLeg(StudyTask):
    """Plan a leg with two locally optimal routes; which side did the solver take?"""

    factors = {
        "kind": f"field kind: {', '.join(KINDS)}",
        "current": "steady or drifting vortex",
        "field": "field index within its kind and current",
        **solver_factors("motion"),
        "field_seed": "root seed of the field designs (fixed for a study)",
    }
    required = ("kind", "current", "field", "solver")
    metrics = {
        "path_time": "path time T_p (the march at the problem's samples), s",
        "path_time_dense": "the path's time marched at 5 m spacing, s",
        "gap_pct": "(path_time - the better route's reference) / reference, %",
        "side_gap_pct": "(path_time - the reference of the side taken) / that reference, %",
        "side": "left or right: the side of the vortex the path goes round",
        "better_side": "the path is on the side of the faster reference",
        "straight_side": "the path is on the straight line's side",
        "feasible": "every constraint met",
        "cost": "path cost (6-14)",
        "cpu_time": "the solver's CPU time, s",
        "evaluations": "cost evaluations",
        "solve_status": "the solver's status",
        "field_name": "kind/current/index", "circulation": "m^2/s", "core": "m",
        "peak_current": "m/s", "offset": "delta / leg length", "drift_speed": "m/s",
        "target_gap_pct": "the design's (T_straight - T_detour) / min, %",
        "reference_gap_pct": "the references' (T_straight - T_detour) / min, %",
        "straight": "the straight line's side", "better": "the faster reference's side",
        "ref_time": "the better route's reference time, s",
        "ref_left": "reference time of the left side, s",
        "ref_right": "reference time of the right side, s",
        "march_check": "|march along a reference track / its shooting time - 1|",
        "design": "the field's centre, core, ends and reference tracks (for the figure)",
        "path": "the path's x, y (thinned)",
    }

    @classmethod
    def check(cls, spec: Any) -> None:
        from armpa_opt.motion.solvers import REGISTRY

        check_solver_task(spec, cls, REGISTRY)
        check_choices(spec, "kind", tuple(KINDS))
        check_choices(spec, "current", CURRENTS)
        check_levels(spec, "field", lambda value: isinstance(value, int) and value >= 0,
                     lambda value: f"must be an integer >= 0, got {value!r}")

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        from armpa_opt.core.rng import spawn_seeds
        from armpa_opt.motion.metrics import dense_evaluation
        from armpa_opt.motion.solvers import REGISTRY

        f = build_field(cell.param("kind"), cell.param("current"), int(cell.param("field")),
                        int(cell.param("field_seed", 0)))
        problem = f.leg.problem()
        (solver_seed,) = spawn_seeds(cell.seed, 1)
        result, row = solve_cell(cell, REGISTRY, cell.param("solver"), problem, layer="motion",
                                 instance=f"multimodal:{f.name}", seed=solver_seed,
                                 time_limit=cell.param("time_limit"))
        row.update(field_facts(f, problem))
        path = result.solution
        if path is None:
            return metric_row(row)
        side = passing_side(path.points, path.times, f.leg.centre_at)
        t = float(row["path_time"])
        dense = float(dense_evaluation(problem, path.x).kin.duration[0])
        own = f.references.get(side)
        row.update(
            path_time_dense=dense, side=side, better_side=side == f.better,
            straight_side=side == f.straight,
            gap_pct=100 * (t - f.best_time) / f.best_time,
            side_gap_pct=100 * (t - own.time) / own.time if own is not None else None,
            path={"x": _thin(path.points[:, 0]), "y": _thin(path.points[:, 1])},
        )
        return metric_row(row)

    @classmethod
    def report_sections(cls, df: Any, spec: Any, fig_dir: Any) -> list[str]:
        from armpa_opt.studies.tasks.multimodal_report import sections

        return sections(df, spec, fig_dir)
