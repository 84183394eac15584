"""Registries build their entries from settings tables, naming the field of any refusal."""

import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.solvers import REGISTRY as MISSION
from armpa_opt.motion.solvers import REGISTRY as MOTION


def test_build_returns_the_configured_solver():
    de = MISSION.build("de", {"pop_size": 12}, where="solvers.de")
    assert de.name == "de" and de.config.engine.pop_size == 12
    assert MOTION.build("pso", None, where="x").name == "pso"


@pytest.mark.parametrize(("name", "settings", "field", "text"), [
    ("nope", {}, "solvers.mission", "unknown mission solver 'nope'; registered: "),
    ("de", {"pop_siz": 3}, "solvers.de.pop_siz", "not a setting"),
    ("de", {"pop_size": -3}, "solvers.de.pop_size", ""),
    ("de", {"pop_size": {"a": 1}}, "solvers.de.pop_size", ""),
])
def test_a_refusal_names_its_field(name, settings, field, text):
    with pytest.raises(ConfigError) as info:
        MISSION.build(name, settings, where="solvers.de", name_field="solvers.mission")
    assert info.value.field == field
    assert text in str(info.value)
