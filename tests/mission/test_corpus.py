"""The binding-budget corpus: regenerable networks whose budget binds, proven optima."""

import math

import pytest

from armpa_opt.core.result import Status
from armpa_opt.mission.corpus import (
    CH7_BUDGET,
    CORPORA,
    FRACTIONS,
    GROUPS,
    build_network_entry,
    corpus_path,
    load_corpus,
)
from armpa_opt.mission.solvers import get_solver

CORPUS = load_corpus()
SMALL = [c for c in CORPUS if c.n_nodes <= 30]
LARGE = [c for c in CORPUS if c.n_nodes > 30]


def test_corpus_shape():
    assert 24 <= len(CORPUS) <= 32
    sizes = sorted({c.n_nodes for c in CORPUS})
    assert sizes[0] >= 15 and sizes[-1] <= 50
    for g in GROUPS:
        assert sum(c.group == g for c in CORPUS) == len(sizes)
    assert all(c.status == "optimal" and c.optimum > 0 for c in CORPUS)


@pytest.mark.parametrize("inst", CORPUS, ids=[c.name for c in CORPUS])
def test_budget_binds_and_network_regenerates(inst):
    net = inst.network()  # raises if the generator no longer reproduces the fingerprint
    assert net.shortest_time() <= net.budget
    if inst.group == f"T={CH7_BUDGET:g}":
        assert net.budget == CH7_BUDGET
    else:
        fraction = FRACTIONS[GROUPS.index(inst.group)]
        assert math.isclose(net.budget, fraction * inst.t_full)
        assert net.budget < inst.t_full  # the unlimited best route does not fit


def _check_optimum(inst):
    res = get_solver("milp-cpsat").solve(inst.network())
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(inst.optimum, rel=1e-9)


@pytest.mark.parametrize("inst", SMALL, ids=[c.name for c in SMALL])
def test_stored_optimum_is_reproven(inst):
    _check_optimum(inst)


@pytest.mark.slow
@pytest.mark.parametrize("inst", LARGE, ids=[c.name for c in LARGE])
def test_stored_optimum_is_reproven_large(inst):
    _check_optimum(inst)


def test_builder_reproduces_a_stored_network():
    first = min(CORPUS, key=lambda c: c.n_nodes)
    entry = build_network_entry(first.n_nodes, first.seed, time_limit=60.0)
    assert entry is not None
    assert (entry["start"], entry["end"], entry["n_edges"]) == (
        first.start,
        first.end,
        first.n_edges,
    )
    stored = {c.group: c.optimum for c in CORPUS if c.seed == first.seed}
    assert {i["group"]: pytest.approx(i["optimum"]) for i in entry["instances"]} == stored


BUNDLED = [(name, inst) for name in CORPORA for inst in load_corpus(corpus_path(name))]


@pytest.mark.parametrize("name,inst", BUNDLED, ids=[f"{n}:{i.name}" for n, i in BUNDLED])
def test_every_bundled_corpus_regenerates(name, inst):
    net = inst.network()  # raises if the generator no longer reproduces the fingerprint
    assert net.shortest_time() <= net.budget
    assert inst.status == "optimal" and inst.optimum > 0


SMALL_BUNDLED = [(n, i) for n, i in BUNDLED if n != "binding" and i.n_nodes <= 22]


@pytest.mark.parametrize("name,inst", SMALL_BUNDLED,
                         ids=[f"{n}:{i.name}" for n, i in SMALL_BUNDLED])
def test_small_bundled_optima_are_reproven_by_branch_and_cut(name, inst):
    """An independent exact model (SCIP branch-and-cut) confirms CP-SAT's stored optima."""
    res = get_solver("milp-bc").solve(inst.network(), time_limit=60.0)
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(inst.optimum, rel=1e-6)


def test_the_study_task_names_every_bundled_corpus():
    from armpa_opt.studies.tasks.mission import MissionCorpus

    text = MissionCorpus.factors["corpus"]
    assert all(name in text for name in CORPORA)
