import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.resources import formulation_path
from armpa_opt.motion.scenarios import (
    DEFAULTS,
    SCENARIOS,
    ScenarioConfig,
    build_scenario,
    load_scenario_config,
)
from armpa_opt.world import VortexCurrent


@pytest.mark.parametrize("name", SCENARIOS)
def test_defaults_are_the_formulation_files(name):
    cfg = load_scenario_config(formulation_path(f"motion_{name.replace('-', '_')}"))
    assert cfg == DEFAULTS[name] and set(DEFAULTS) == set(SCENARIOS)


def test_keys_left_out_come_from_the_shipped_scenario(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[scenario]\nname = "ch6-s2"\nn_static = 1\n', encoding="utf-8")
    cfg = load_scenario_config(p)
    assert cfg == DEFAULTS["ch6-s2"].model_copy(update={"n_static": 1})
    # a scenario of one's own starts from scenario 1
    own = ScenarioConfig(name="mine", speed=2.0)
    assert own == DEFAULTS["ch6-s1"].model_copy(update={"name": "mine", "speed": 2.0})


def test_scenario_file_errors_name_the_field(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[scenario]\nname = "ch6-s1"\nmap = "mars"\n', encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_scenario_config(p)
    assert info.value.field == "scenario.map"
    p.write_text('[scenario]\nname = "ch6-s1"\nwindow = 3.0\n', encoding="utf-8")
    with pytest.raises(ConfigError, match="unknown key") as info:
        load_scenario_config(p)
    assert info.value.field == "scenario.window"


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
