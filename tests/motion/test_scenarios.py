from pathlib import Path

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.motion.scenarios import DEFAULTS, build_scenario, load_scenario_config
from armpa_opt.world import VortexCurrent

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["ch6-s1", "ch6-s2"])
def test_formulation_files_match_defaults(name):
    cfg = load_scenario_config(ROOT / "formulations" / f"motion_{name.replace('-', '_')}.toml")
    assert cfg == DEFAULTS[name]


def test_scenarios_are_seeded():
    a, b = build_scenario("ch6-s2", 3), build_scenario("ch6-s2", 3)
    np.testing.assert_array_equal(a.start, b.start)
    c = build_scenario("ch6-s2", 4)
    assert not np.array_equal(a.start, c.start)


def test_scenario_1_spans_four_current_steps():
    sc = build_scenario("ch6-s1", 0)
    assert isinstance(sc.world.current, VortexCurrent)
    p = sc.problem()
    t_straight = p.distance / p.speed
    steps = t_straight / sc.world.current.update_period
    assert 3.0 <= steps <= 5.0
    assert len(sc.truth) == 0


def test_scenario_2_has_map_and_obstacles():
    sc = build_scenario("ch6-s2", 0)
    p = sc.problem()
    assert p.grid is not None and len(p.obstacles) == 5
    assert sc.expected_time == 1800.0 and p.speed == 2.5
    assert {o.kind for o in sc.truth} == {"static", "buoyant"}


def test_unknown_scenario():
    with pytest.raises(ConfigError):
        build_scenario("ch6-s9", 0)
