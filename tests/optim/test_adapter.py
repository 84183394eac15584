"""The one adapter from solver settings to an engine, in both layers."""

from __future__ import annotations

import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.solvers.base import REGISTRY as MISSION
from armpa_opt.motion.solvers.base import REGISTRY as MOTION
from armpa_opt.optim import BBOConfig, DEConfig, PSOConfig

ENGINES = {"de": DEConfig, "pso": PSOConfig, "bbo": BBOConfig}


@pytest.mark.parametrize("registry", [MISSION, MOTION], ids=["mission", "motion"])
@pytest.mark.parametrize("name", sorted(ENGINES))
def test_flat_engine_settings_land_in_the_engine(registry, name):
    solver = registry.get(name)(pop_size=12, iterations=7)
    assert isinstance(solver.config.engine, ENGINES[name])
    assert (solver.config.engine.pop_size, solver.config.engine.iterations) == (12, 7)
    assert {"pop_size", "iterations", "engine"} <= registry.get(name).setting_names()


def test_each_layer_has_the_books_defaults():
    # mission (5.5): population 70, CR 0.2; motion (6.3): population 120, CR 0.4
    assert MISSION.get("de")().config.engine == DEConfig()
    motion = MOTION.get("de")().config.engine
    assert (motion.pop_size, motion.iterations, motion.cr) == (120, 100, 0.4)
    pso = MOTION.get("pso")().config.engine
    assert (pso.c1, pso.c2, pso.w_max, pso.w_min) == (1.8, 2.5, 1.5, 0.5)
    bbo = MOTION.get("bbo")().config.engine
    assert (bbo.m_max, bbo.mu) == (0.1, 1.0)


@pytest.mark.parametrize("registry", [MISSION, MOTION], ids=["mission", "motion"])
def test_a_wrong_engine_or_a_bad_engine_value_names_the_field(registry):
    solver = registry.get("de")()
    with pytest.raises(ConfigError, match="engine"):
        registry.get("pso")(solver.config)
    with pytest.raises(ConfigError, match="cr"):
        registry.get("de")(cr=1.5)
    with pytest.raises(ConfigError, match="pop_size"):
        registry.get("bbo")(pop_size=2)


def test_a_motion_budget_replaces_the_engines_iterations():
    solver = MOTION.get("pso")(pop_size=20).with_budget(5)
    assert (solver.config.engine.pop_size, solver.config.engine.iterations) == (20, 5)
