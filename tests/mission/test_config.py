import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.resources import formulation_path
from armpa_opt.mission.config import MissionFormulation, load_formulation
from armpa_opt.mission.evaluate import CostWeights

CH5 = formulation_path("mission_ch5")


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


@pytest.mark.parametrize(("text", "field"), [
    ("[network]\nn_nodez = 3\n", "network.n_nodez"),
    ("[network]\nn_nodes = 1\n", "network.n_nodes"),
    ("[phi]\nphi2 = -1.0\n", "phi.phi2"),
    ("[phi]\nphi6 = 1.0\n", "phi.phi6"),
    ("[solvers.de]\ncr = 7.0\n", "solvers.de.cr"),
    ("[solvers.no-such]\npop_size = 7\n", "solvers.no-such"),
    ('objective = "fastest"\n', "objective"),
    ("extra = 1\n", "extra"),
])
def test_errors_name_the_table_and_key(tmp_path, text, field):
    p = tmp_path / "f.toml"
    p.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_formulation(p)
    assert info.value.field == field


def test_phi_is_read_and_keys_left_out_are_the_books(tmp_path):
    p = tmp_path / "f.toml"
    p.write_text("[phi]\nphi5 = 100.0\n\n[network]\nn_nodes = 12\n")
    f = load_formulation(p)
    assert f.phi == CostWeights(phi5=100.0)
    book = load_formulation(CH5)
    assert f.network.n_nodes == 12 and f.network.budget == book.network.budget
    assert f.objective == book.objective and f.solvers == {}
    assert MissionFormulation().phi == book.phi
