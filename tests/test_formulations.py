"""Every shipped formulation loads with its reader and holds the book's numbers (SPEC).

The formulation files are the one place the book's defaults are written: the
Python defaults of the loop, the chapter-7 world and the chapter-6 scenarios
are read from them, so changing a file changes the default.
"""

from __future__ import annotations

import contextlib
import shutil

import numpy as np
import pytest

from armpa_opt.core import resources as core_resources
from armpa_opt.core.errors import ConfigError
from armpa_opt.core.resources import formulation_path, list_formulations
from armpa_opt.mission.config import MissionFormulation, load_formulation
from armpa_opt.mission.evaluate import CostWeights
from armpa_opt.mission.generate import NetworkConfig
from armpa_opt.motion.scenarios import DEFAULTS, build_scenario, load_scenario_config, load_zermelo
from armpa_opt.motion.solvers import REGISTRY as MOTION
from armpa_opt.synchron.config import ArmpaConfig, chapter7_world, read_config
from armpa_opt.synchron.settings import SynchronConfig
from armpa_opt.world import ShearCurrent
from armpa_opt.world.config import WorldConfig
from armpa_opt.world.world import read_world_config


def check_armpa_ch7(cfg):
    # 7.3.1: T_nabla = 14 400 s, 30-50 waypoints, REMUS-100 at 2.5 m/s, DE in both layers
    assert cfg.network.budget == 14_400.0
    assert (cfg.network.nodes_min, cfg.network.nodes_max) == (30, 50)
    assert cfg.world.vehicle.speed == 2.5 and cfg.world.map.source == "whitsunday"
    assert (cfg.solvers.mission, cfg.solvers.motion) == ("de", "de")
    mission = cfg.solvers.mission_options
    motion = MOTION.get(cfg.solvers.motion)(**cfg.solvers.motion_options)
    assert motion.config.engine.pop_size == 120 and motion.config.engine.iterations == 100
    from armpa_opt.mission.solvers import REGISTRY as MISSION

    engine = MISSION.get(cfg.solvers.mission)(**mission).config.engine
    assert engine.pop_size == 70 and engine.iterations == 100
    assert cfg.loop.phi.phi5 == 1000.0 and cfg.loop.cpu_weight == 1.0
    # the file is the default
    assert cfg == ArmpaConfig() == read_config(None)
    assert cfg.world == chapter7_world()
    assert cfg.loop == SynchronConfig()


def check_armpa_quick(cfg):
    assert cfg.network.budget == 9000.0 and cfg.loop.objective == "orienteering"
    # keys the file leaves out of [loop] are armpa_ch7's
    book = SynchronConfig()
    assert cfg.loop.time_reserve == book.time_reserve and cfg.loop.phi == book.phi
    assert cfg.solvers.motion_options == {"pop_size": 60, "iterations": 60}


def check_mission_ch5(f):
    # 5.5, Table 5.1: T_nabla = 3.42e4 s, a pool of 30 tasks, DE/PSO/BBO with pop 70, 100 it.
    assert f.objective == "book"
    assert f.network.budget == 34_200.0 and f.network.n_tasks == 30
    assert f.network.speed == 2.5
    assert f.network.priority == (1.0, 10.0) and f.network.risk == (0.0, 100.0)
    assert f.network.duration == (20.0, 200.0)
    for name in ("de", "pso", "bbo"):
        engine = f.solver(name).config.engine
        assert (engine.pop_size, engine.iterations) == (70, 100)
    assert f.solver("de").config.engine.cr == 0.2
    assert (f.solver("pso").config.engine.c1, f.solver("pso").config.engine.c2) == (1.5, 2.0)
    assert (f.solver("bbo").config.engine.m_max, f.solver("bbo").config.engine.mu) == (0.5, 0.2)
    assert f.phi == CostWeights(phi1=1.0, phi2=10.0, phi3=1.0, phi4=1.0, phi5=10.0)
    # a formulation without a file is this one; the runtime dataclasses agree with it
    default = MissionFormulation()
    assert (default.network, default.phi) == (f.network, f.phi)
    assert f.network == NetworkConfig() and f.phi == CostWeights()


def check_motion_ch6_s1(cfg):
    # 6.4 scenario 1: currents only, 4 time steps, noise 0.15-0.7, |v| = 2.5 m/s
    assert cfg.name == "ch6-s1" and cfg.map == "none" and cfg.window_km == 3.5
    assert cfg.speed == 2.5 and cfg.expected_time == 1800.0 and cfg.current_steps == 4
    assert (cfg.noise_min, cfg.noise_max) == (0.15, 0.7)
    assert (cfg.vortices_min, cfg.vortices_max) == (5, 8)
    assert cfg.n_static + cfg.n_buoyant == 0
    assert cfg == DEFAULTS["ch6-s1"]


def check_motion_ch6_s2(cfg):
    # 6.4 scenario 2: + the map and uncertain static and buoyant obstacles, T_eps = 1800 s
    assert cfg.name == "ch6-s2" and cfg.map == "whitsunday"
    assert cfg.speed == 2.5 and cfg.expected_time == 1800.0
    assert cfg.n_static > 0 and cfg.n_buoyant > 0
    assert cfg == DEFAULTS["ch6-s2"]


def check_whitsunday(cfg):
    # 1.4: REMUS-100; 1.2: 5-8 vortices, peak current ~1 m/s
    v = cfg.vehicle
    assert (v.speed, v.u_max, v.sway_max, v.yaw_rate_max_deg) == (2.5, 2.7, 0.5, 17.0)
    assert (v.depth_min, v.depth_max, v.range) == (0.0, 100.0, 55_000.0)
    assert 5 <= cfg.current.count <= 8 and cfg.current.speed_max == 1.0
    assert cfg.map.source == "whitsunday"
    # the file writes out the world schema's defaults
    assert cfg == WorldConfig()


def check_zermelo(leg):
    # 3.6: V = 2 m/s, D = 1000 m, k = 0.002 1/s: T* = 481.94 s against 500 s straight
    assert (leg.speed, leg.distance, leg.k) == (2.0, 1000.0, 0.002)
    assert leg.reference_time == pytest.approx(481.94, abs=0.01)
    p = leg.problem()
    assert isinstance(p.current, ShearCurrent) and p.current.k == 0.002
    assert p.speed == 2.0 and p.grid is None and p.kinematics == "crab"
    assert float(p.cost(p.straight()[None])[0]) == pytest.approx(500.0, rel=1e-3)


READERS = {
    "armpa_ch7": (read_config, check_armpa_ch7),
    "armpa_quick": (read_config, check_armpa_quick),
    "mission_ch5": (load_formulation, check_mission_ch5),
    "motion_ch6_s1": (load_scenario_config, check_motion_ch6_s1),
    "motion_ch6_s2": (load_scenario_config, check_motion_ch6_s2),
    "whitsunday": (read_world_config, check_whitsunday),
    "zermelo": (load_zermelo, check_zermelo),
}


def test_every_formulation_has_a_reader():
    assert list_formulations() and set(list_formulations()) == set(READERS)


@pytest.mark.parametrize("name", list_formulations())
def test_formulation_loads_with_the_book_numbers(name):
    read, check = READERS[name]
    check(read(formulation_path(name)))


def test_zermelo_leg_is_solved_to_its_closed_form():
    from armpa_opt.core.result import Status
    from armpa_opt.motion.solvers import get_solver

    leg = load_zermelo()
    r = get_solver("nlp-ipopt").solve(leg.problem(), seed=0)
    assert r.status is Status.FEASIBLE
    assert abs(r.metrics["path_time"] - leg.reference_time) / leg.reference_time < 0.005


# ---------------------------------------------------------------- the files are the defaults


@contextlib.contextmanager
def _edited_copy(folder):
    """A copy of the shipped formulations in ``folder``, read in their place while open.

    Yields ``edit(name, old, new)``; on exit the shipped files are read again.
    """
    for name in list_formulations():
        shutil.copy(formulation_path(name), folder / f"{name}.toml")

    def edit(name, old, new):
        p = folder / f"{name}.toml"
        text = p.read_text(encoding="utf-8")
        assert old in text
        p.write_text(text.replace(old, new, 1), encoding="utf-8")
        core_resources.shipped.cache_clear()

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(core_resources, "formulation_path", lambda name: folder / f"{name}.toml")
        core_resources.shipped.cache_clear()
        try:
            yield edit
        finally:
            core_resources.shipped.cache_clear()


@pytest.fixture
def edited_formulations(tmp_path):
    """A copy of the shipped formulations, read in their place; edit with ``edit(name, a, b)``."""
    with _edited_copy(tmp_path) as edit:
        yield edit


def test_changing_a_formulation_file_changes_the_python_default(edited_formulations, tmp_path):
    assert SynchronConfig().late_tolerance == 0.0
    edited_formulations("armpa_ch7", "late_tolerance = 0.0", "late_tolerance = 42.0")
    edited_formulations("armpa_ch7", "phi5 = 1000.0", "phi5 = 500.0")
    edited_formulations("armpa_ch7", "n_static = 1", "n_static = 4")
    edited_formulations("motion_ch6_s1", "expected_time = 1800.0", "expected_time = 1500.0")
    assert SynchronConfig().late_tolerance == 42.0 and SynchronConfig().phi.phi5 == 500.0
    assert SynchronConfig().late_tolerance == 42.0
    assert ArmpaConfig().world.obstacles.n_static == 4
    # a file of one's own that leaves the key out takes the edited default
    own = tmp_path / "own.toml"
    own.write_text("[loop]\nsamples = 60\n", encoding="utf-8")
    cfg = read_config(own)
    assert cfg.loop.late_tolerance == 42.0 and cfg.loop.samples == 60
    assert DEFAULTS["ch6-s1"].expected_time == 1500.0
    assert build_scenario("ch6-s1", 0).expected_time == 1500.0
    # the mission layer's dataclasses read theirs from mission_ch5.toml too
    edited_formulations("mission_ch5", "n_tasks = 30", "n_tasks = 12")
    edited_formulations("mission_ch5", "phi2 = 10.0", "phi2 = 7.0")
    assert NetworkConfig().n_tasks == 12 and CostWeights().phi2 == 7.0


def test_shipped_defaults_are_restored(tmp_path):
    shipped = SynchronConfig().late_tolerance
    with _edited_copy(tmp_path) as edit:
        edit("armpa_ch7", f"late_tolerance = {shipped!r}", "late_tolerance = 42.0")
        assert SynchronConfig().late_tolerance == 42.0
    # after the copy is closed the shipped files are read again
    assert SynchronConfig().late_tolerance == shipped != 42.0


# ---------------------------------------------------------------- new keys and their checks


def test_phi_and_cpu_weight_are_set_from_the_file(tmp_path):
    p = tmp_path / "armpa.toml"
    p.write_text("[loop]\ncpu_weight = 0.25\n\n[loop.phi]\nphi5 = 10.0\n", encoding="utf-8")
    cfg = read_config(p)
    settings = cfg.loop
    assert settings.cpu_weight == 0.25
    # the factors left out keep the file's defaults
    assert settings.phi == CostWeights(phi1=1.0, phi2=10.0, phi3=1.0, phi4=1.0, phi5=10.0)
    p.write_text("[loop.phi]\nphi6 = 1.0\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="phi6") as info:
        read_config(p)
    assert info.value.field == "loop.phi.phi6"
    p.write_text("[loop]\ncpu_weight = -1.0\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        read_config(p)
    assert info.value.field == "loop.cpu_weight"


def test_phi_and_cpu_weight_reach_the_harness(tmp_path):
    from armpa_opt.synchron.config import build_mission

    p = tmp_path / "armpa.toml"
    p.write_text(
        "[network]\nnodes_min = 8\nnodes_max = 8\nn_tasks = 5\nbudget = 9000.0\n"
        "[loop]\ncpu_weight = 0.5\n[loop.phi]\nphi5 = 50.0\n", encoding="utf-8")
    _, _, harness = build_mission(read_config(p), seed=1)
    assert harness.config.cpu_weight == 0.5 and harness.config.phi.phi5 == 50.0


@pytest.mark.parametrize(("table", "field"), [
    ("[solvers.motion_options]\npop_siz = 10\n", "solvers.motion_options.pop_siz"),
    ("[solvers.mission_options]\ncr = 7.0\n", "solvers.mission_options.cr"),
    ('[solvers]\nmotion = "no-such-solver"\n', "solvers.motion"),
])
def test_solver_options_are_checked_when_the_file_is_read(tmp_path, table, field):
    p = tmp_path / "armpa.toml"
    p.write_text(table, encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        read_config(p)
    assert info.value.field == field


def test_options_of_the_shipped_solver_do_not_follow_another_solver(tmp_path):
    p = tmp_path / "armpa.toml"
    p.write_text('[solvers]\nmission = "milp-cpsat"\n', encoding="utf-8")
    cfg = read_config(p)
    assert cfg.solvers.mission == "milp-cpsat" and cfg.solvers.mission_options == {}
    assert cfg.solvers.motion == "de"


def test_runtime_settings_are_checked_by_the_section():
    with pytest.raises(ConfigError) as info:
        SynchronConfig(time_reserve=1.5)
    assert info.value.field == "time_reserve"
    assert SynchronConfig(samples=60).samples == 60


def test_zermelo_file_errors_name_the_field(tmp_path):
    p = tmp_path / "z.toml"
    text = formulation_path("zermelo").read_text(encoding="utf-8")
    p.write_text(text.replace("k = 0.002", "k = -1.0"), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_zermelo(p)
    assert info.value.field == "current.k"
    p.write_text(text.replace("goal = [1000.0, 0.0, 50.0]", "goal = [1000.0, 5.0, 50.0]"),
                 encoding="utf-8")
    with pytest.raises(ConfigError, match="along x"):
        load_zermelo(p)


def test_zermelo_leg_off_the_origin_keeps_its_closed_form(tmp_path):
    p = tmp_path / "z.toml"
    text = formulation_path("zermelo").read_text(encoding="utf-8")
    text = text.replace("start = [0.0, 0.0, 50.0]", "start = [500.0, 2000.0, 50.0]")
    p.write_text(text.replace("goal = [1000.0, 0.0, 50.0]", "goal = [1500.0, 2000.0, 50.0]"),
                 encoding="utf-8")
    leg = load_zermelo(p)
    assert leg.reference_time == pytest.approx(load_zermelo().reference_time)
    # the shear is zero on the leg's own line, as in the benchmark
    u = leg.problem().current.velocity(np.array([[800.0, 2000.0, 50.0]]), 0.0)
    assert abs(float(u[0, 0])) < 1e-12


@pytest.mark.parametrize("value", ["0", "1", '"yes"', '"false"'])
def test_a_flag_takes_only_true_or_false(tmp_path, value):
    # pydantic alone would read 0, 1 and "yes" as booleans: a number in a flag is more
    # often a value written under the wrong key, so it is refused with the field named
    path = tmp_path / "armpa.toml"
    path.write_text(f"[loop]\nadapt_speed = {value}\n")
    with pytest.raises(ConfigError, match=r"loop\.adapt_speed.*true or false"):
        read_config(path)
    path.write_text("[loop]\nadapt_speed = false\n")
    assert read_config(path).loop.adapt_speed is False


def test_the_network_table_is_held_to_the_generators_bounds(tmp_path):
    # one schema of bounds: what the generator refuses, the file is refused for when read
    path = tmp_path / "armpa.toml"
    path.write_text("[network]\nneighbours_mean = 0.5\n")
    with pytest.raises(ConfigError, match=r"network\.neighbours_mean: needs mean >= 1"):
        read_config(path)
    path.write_text("[network]\nnodes_min = 3\nnodes_max = 3\nn_tasks = 2\n")
    assert read_config(path).network.nodes_max == 3
