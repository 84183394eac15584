"""The ``motion_multimodal`` study: its shooting reference, side classifier, fields and cells."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from armpa_opt.studies.tasks.multimodal import (
    GAP_TOL,
    VortexLeg,
    build_field,
    march_check,
    passing_side,
)
from armpa_opt.studies.tasks.shooting import extremals
from armpa_opt.world.current import CurrentField, ShearCurrent, TimeVariation, UniformCurrent

REFERENCE_TOL = 1e-5
"""Relative accuracy claimed for a shooting reference."""
FIELD = ("detour", "steady", 0, 7)
"""The quick study's field (``field_seed = 7`` as in the spec)."""


def straight_line_time(d: np.ndarray, c: np.ndarray, speed: float) -> float:
    """SPEC 3.6: ``T = [−d·c + sqrt((d·c)² + (V² − |c|²)|d|²)] / (V² − |c|²)``."""
    dc, w = float(d @ c), speed**2 - float(c @ c)
    return (-dc + math.sqrt(dc * dc + w * float(d @ d))) / w


@pytest.mark.parametrize("c", [(0.8, 0.6), (-1.0, 0.5), (0.0, 0.0)])
def test_shooting_meets_the_uniform_current_closed_form(c):
    a, b = np.array([0.0, 0.0, 10.0]), np.array([2000.0, 500.0, 10.0])
    found = extremals(UniformCurrent(*c), a, b, 2.5)
    assert len(found) == 1
    ex = found[0]
    expected = straight_line_time((b - a)[:2], np.array(c), 2.5)
    assert ex.time == pytest.approx(expected, rel=REFERENCE_TOL)
    # the track is the straight line, from the start to the goal
    d = (b - a)[:2] / np.linalg.norm((b - a)[:2])
    off = (ex.points - a[:2]) @ np.array([-d[1], d[0]])
    assert np.abs(off).max() < 0.5
    assert ex.points[0] == pytest.approx(a[:2]) and ex.points[-1] == pytest.approx(b[:2])


def test_shooting_meets_the_zermelo_shear_closed_form():
    from scipy.optimize import brentq

    speed, k, dist = 2.0, 0.002, 1000.0

    def reach(theta):  # D = (V/k)[ln(sec θ0 + tan θ0) + sec θ0 tan θ0] − D
        sec, tan = 1 / math.cos(theta), math.tan(theta)
        return speed / k * (math.log(sec + tan) + sec * tan) - dist

    theta0 = brentq(reach, 1e-6, 1.5, xtol=1e-14)
    expected = 2 * math.tan(theta0) / k
    assert expected == pytest.approx(481.9446, abs=1e-4)
    found = extremals(ShearCurrent(k=k), (0, 0, 10.0), (dist, 0, 10.0), speed)
    assert found[0].time == pytest.approx(expected, rel=REFERENCE_TOL)
    assert found[0].theta0 == pytest.approx(theta0, abs=1e-5)


@dataclass(frozen=True)
class SteppedUniform(CurrentField):
    """A uniform current that changes at given times (a piecewise field's snapshots)."""

    time_variation: ClassVar[TimeVariation] = TimeVariation.PIECEWISE
    starts: tuple[float, ...]
    velocities: tuple[tuple[float, float], ...]

    @property
    def n_snapshots(self) -> int:
        return len(self.starts)

    def snapshot_start(self, k: int) -> float:
        return self.starts[k]

    def snapshot_index(self, t):
        return np.searchsorted(self.starts, np.asarray(t, dtype=float), side="right") - 1

    def _velocity(self, pts, t):
        out = np.zeros(pts.shape)
        out[..., :2] = np.asarray(self.velocities)[np.clip(self.snapshot_index(t), 0, None)]
        return out


def test_shooting_cuts_its_steps_where_a_snapshot_changes():
    """Uniform in space, stepped in time: the heading is constant, ``|d − ∫c| = V T``."""
    from scipy.optimize import brentq

    field = SteppedUniform(starts=(0.0, 301.0, 777.0), velocities=((0.6, 0.0), (-0.4, 0.8),
                                                                    (0.2, -0.5)))
    a, b, speed = np.array([0.0, 0.0, 5.0]), np.array([3000.0, -1200.0, 5.0]), 2.5

    def drift(t):  # ∫_0^t c dt
        edges = [*field.starts, math.inf]
        return sum(np.asarray(v) * max(0.0, min(t, edges[i + 1]) - edges[i])
                   for i, v in enumerate(field.velocities))

    expected = brentq(lambda t: np.linalg.norm((b - a)[:2] - drift(t)) - speed * t, 1.0, 5000.0,
                      xtol=1e-10)
    found = extremals(field, a, b, speed, step=7.0)  # steps straddle both changes
    assert len(found) == 1
    assert found[0].time == pytest.approx(expected, rel=REFERENCE_TOL)


def _line(a, b, n=100):
    s = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(a, float) + s * (np.asarray(b, float) - np.asarray(a, float))


def _still(centre):
    return lambda t: np.broadcast_to(np.asarray(centre, float), np.shape(t) + (2,))


def test_passing_side_of_hand_made_paths():
    t = np.linspace(0.0, 1000.0, 100)
    centre = _still((0.0, 0.0))
    east_north = _line((-1000, 300), (1000, 300))
    assert passing_side(east_north, t, centre) == "left"  # the centre on its right
    assert passing_side(east_north[::-1], t, centre) == "right"  # westward
    assert passing_side(_line((-1000, -300), (1000, -300)), t, centre) == "right"
    # a detour below the centre from ends whose chord passes above it
    x = np.linspace(-1000, 1000, 200)
    detour = np.column_stack([x, 200 - 900 * np.exp(-(x / 400) ** 2)])
    assert passing_side(detour, np.linspace(0, 1000, 200), centre) == "right"
    # a wiggly path that crosses the line through the centre twice stays on its side
    wiggle = np.column_stack([x, 300 + 250 * np.sin(x / 150)])
    assert passing_side(wiggle, np.linspace(0, 1000, 200), centre) == "left"
    # above the centre with a clockwise turn round it on the way, once or twice
    for turns in (1, 2):
        a = np.linspace(0.5 * math.pi, 0.5 * math.pi - 2 * math.pi * turns, 100 * turns)
        loop = np.vstack([_line((-1000, 300), (0, 300)),
                          np.column_stack([300 * np.cos(a), 300 * np.sin(a)]),
                          _line((0, 300), (1000, 300))])
        assert passing_side(loop, np.linspace(0, 1000, len(loop)), centre) == "loop"


def test_passing_side_follows_a_moving_centre():
    # the centre starts below the line and moves north at 2 m/s: when the vehicle
    # passes x = 0 (t = 500 s) it is 500 m above the line, so the path went below it
    t = np.linspace(0.0, 1000.0, 100)
    path = _line((-1000, 0), (1000, 0))

    def rising(tt):
        tt = np.asarray(tt, dtype=float)
        return np.stack([np.zeros_like(tt), -500.0 + 2.0 * tt], axis=-1)

    assert passing_side(path, t, rising) == "right"
    assert passing_side(path, t, _still((0.0, -500.0))) == "left"


@pytest.fixture(scope="module")
def field():
    return build_field(*FIELD)


def test_a_fields_sides_bracket_as_designed(field):
    leg: VortexLeg = field.leg
    assert set(field.references) == {"left", "right"}
    # the detour side is the faster by the designed amount
    assert field.better == field.detour != field.straight
    assert 0.03 <= field.target_gap <= 0.10
    assert field.gap == pytest.approx(field.target_gap, abs=GAP_TOL)
    assert field.references[field.straight].time > field.references[field.detour].time
    # the peak current stays below the vehicle's speed
    problem = leg.problem()
    assert field.peak_current < problem.speed
    assert leg.current().speed_max_estimate(problem.bounds, depths=(10.0,)) < problem.speed
    for side, ex in field.references.items():
        assert passing_side(ex.points, ex.times, leg.centre_at) == side
        # the march along the shooting track agrees with its time
        assert abs(march_check(problem, ex)) < REFERENCE_TOL


def test_no_spline_beats_a_sides_reference(field):
    """IPOPT from each side's track fitted as a spline: on that side, never faster."""
    from armpa_opt.motion.metrics import dense_evaluation
    from armpa_opt.motion.solvers import get_solver

    problem = field.leg.problem()
    for side, ex in field.references.items():
        pts = np.column_stack([ex.points, np.full(len(ex.points), field.leg.start[2])])
        x0 = problem.basis.fit(pts, problem.start, problem.goal)
        res = get_solver("nlp-ipopt", n_starts=1, refine_iterations=0).solve(
            problem, seed=0, warm_start=x0)
        path = res.solution
        assert passing_side(path.points, path.times, field.leg.centre_at) == side
        dense = float(dense_evaluation(problem, path.x).kin.duration[0])
        resolution = abs(path.duration - dense)
        assert dense >= ex.time * (1 - REFERENCE_TOL)
        assert path.duration >= ex.time * (1 - REFERENCE_TOL) - resolution
        assert path.duration <= ex.time * 1.002  # and the reference is tight


def test_quick_study_runs_and_its_page_rebuilds(tmp_path, field):
    from armpa_opt.studies import Store, load_spec, run_study
    from armpa_opt.studies.report import write_report

    spec = load_spec("motion_multimodal", quick=True)
    summary = run_study(spec, tmp_path / "q.sqlite", quick=True)
    assert summary.run == 2 and summary.failed == 0
    with Store.for_reading(tmp_path / "q.sqlite") as store:
        rows = [c.row for c in store.cells()]
    assert {r["solver"] for r in rows} == {"de", "nlp-ipopt"}
    for r in rows:
        assert r["side"] in ("left", "right") and isinstance(r["better_side"], bool)
        assert r["better_side"] == (r["side"] == r["better"])
        assert r["gap_pct"] >= -100 * REFERENCE_TOL
        assert r["side_gap_pct"] >= -100 * REFERENCE_TOL
        assert r["ref_time"] == pytest.approx(field.best_time)
        assert len(r["path"]["x"]) == len(r["path"]["y"]) <= 50
    page = write_report(spec, tmp_path / "q.sqlite", tmp_path / "docs" / "mm.md")
    text = page.read_text()
    for heading in ("## The better route", "## Paired comparisons", "## Paths on one field",
                    "## Fields and their references"):
        assert heading in text
    pngs = {p.name: p.read_bytes() for p in (tmp_path / "docs" / "mm").glob("*.png")}
    assert set(pngs) == {"better_route.png", "paths.png", "gap.png"}
    again = write_report(spec, tmp_path / "q.sqlite", tmp_path / "docs" / "mm.md")
    assert again.read_text() == text
    assert {p.name: p.read_bytes() for p in (tmp_path / "docs" / "mm").glob("*.png")} == pngs


def test_spec_names_a_bad_kind(tmp_path):
    from armpa_opt.core.errors import ConfigError
    from armpa_opt.studies import load_spec

    spec = tmp_path / "bad.toml"
    spec.write_text('name = "bad"\ntitle = "bad"\ntask = "motion_multimodal"\n'
                    'metrics = ["gap_pct"]\n[factors]\nkind = ["tied", "lopsided"]\n'
                    'current = ["steady"]\nfield = [0]\nsolver = ["de"]\n', encoding="utf-8")
    with pytest.raises(ConfigError, match=r"factors.kind\[1\]: must be one of"):
        load_spec(spec)
