from pathlib import Path

import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.config import load_formulation

CH5 = Path(__file__).parents[2] / "formulations" / "mission_ch5.toml"


def test_chapter5_formulation_loads():
    f = load_formulation(CH5)
    assert f.objective == "book"
    assert f.network.budget == 3.42e4 and f.network.n_tasks == 30
    assert f.network.duration == (20.0, 200.0)
    de = f.solver("de")
    assert de.config.engine.pop_size == 70 and de.config.engine.cr == 0.2
    assert f.solver("pso").config.engine.c2 == 2.0


def test_bad_formulation(tmp_path):
    p = tmp_path / "f.toml"
    p.write_text("[network]\nn_nodez = 3\n")
    with pytest.raises(ConfigError, match="n_nodez"):
        load_formulation(p)
    p.write_text("[solvers.de]\ncr = 7.0\n")
    with pytest.raises(ConfigError, match="cr"):
        load_formulation(p)
