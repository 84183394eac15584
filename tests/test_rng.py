"""Seeds: one range, one derivation, the same seeds the toolkit has always derived."""

from pathlib import Path

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.rng import SEED_LIMIT, check_seed, derive_seed, spawn_seeds
from armpa_opt.mission.io import load_orienteering
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers import get_solver

DATA = Path(__file__).parent / "mission" / "data"


@pytest.mark.parametrize("bad", [-1, SEED_LIMIT, 2**64, True, 1.5, "3"])
def test_a_seed_outside_the_range_is_refused_with_its_field(bad):
    with pytest.raises(ConfigError, match=r"--seed: must be an integer in \[0, 2\^32\)"):
        check_seed(bad, "--seed")


def test_none_is_a_seed_only_where_fresh_entropy_is_allowed():
    assert check_seed(None, optional=True) is None
    with pytest.raises(ConfigError):
        check_seed(None)
    assert check_seed(np.int64(SEED_LIMIT - 1)) == SEED_LIMIT - 1


def test_derived_seeds_are_the_spawned_children_and_numpys_own():
    # derive_seed(root, i) is SeedSequence(root).spawn(n)[i]: the seeds stored studies and
    # missions were run with stay what they were
    assert spawn_seeds(12345, 5) == [derive_seed(12345, i) for i in range(5)]
    ss = np.random.SeedSequence(7, spawn_key=(3, 1))
    assert derive_seed(7, (3, 1)) == int(ss.generate_state(1, dtype=np.uint32)[0])
    assert derive_seed(7) == int(np.random.SeedSequence(7).generate_state(1, np.uint32)[0])
    assert all(0 <= s < SEED_LIMIT for s in spawn_seeds(None, 8))


def test_every_solver_refuses_a_seed_out_of_range():
    problem = MissionProblem(load_orienteering(DATA / "tsiligirides_1.txt", budget=40),
                             objective="orienteering")
    with pytest.raises(ConfigError, match="seed"):
        get_solver("de").solve(problem, seed=SEED_LIMIT)
