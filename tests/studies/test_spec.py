"""Spec validation: a bad spec names the field; seeds derive from the root."""

from __future__ import annotations

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.studies import load_spec, plan_cells
from armpa_opt.studies.spec import replicate_seed

MISSION = """
name = "m"
title = "m"
task = "mission_solve"
formulation = "{formulation}"
metrics = ["{metric}"]
[factors]
solver = ["de", "{solver}"]
{factor} = [10]
"""


def _mission(write_spec, **kw):
    values = {"formulation": "mission_ch5", "metric": "cost", "solver": "pso",
              "factor": "n_nodes", **kw}
    text = MISSION
    for k, v in values.items():
        text = text.replace("{" + k + "}", v)
    return write_spec(text.replace("{", "{{").replace("}", "}}"))


def test_every_shipped_spec_validates_full_and_quick():
    from pathlib import Path

    specs = sorted(Path("studies").glob("*.toml"))
    assert len(specs) >= 10
    for path in specs:
        spec = load_spec(path)
        quick = load_spec(path, quick=True)
        assert len(plan_cells(quick)) <= 12 < len(plan_cells(spec)) or spec.task == "perf"


@pytest.mark.parametrize("kw, field, text", [
    ({"solver": "nope"}, "factors.solver[1]", "unknown mission solver 'nope'"),
    ({"formulation": "no_such_formulation"}, "formulation", "not a built-in formulation"),
    ({"metric": "happiness"}, "metrics[0]", "unknown metric 'happiness'"),
    ({"factor": "n_nodez"}, "factors.n_nodez", "not a factor of task 'mission_solve'"),
])
def test_bad_spec_names_the_field(write_spec, kw, field, text):
    path = _mission(write_spec, **kw)
    with pytest.raises(ConfigError) as err:
        load_spec(path)
    assert err.value.field == field
    assert text in str(err.value)


def test_unknown_key_and_task(write_spec):
    path = write_spec('name = "x"\ntitle = "x"\ntask = "probe"\nmetrics = ["value"]\n'
                      'replicate = 3\n')
    with pytest.raises(ConfigError, match="replicate: unknown key"):
        load_spec(path)
    path = write_spec('name = "x"\ntitle = "x"\ntask = "nothing"\nmetrics = ["value"]\n')
    with pytest.raises(ConfigError, match="task: unknown task kind 'nothing'"):
        load_spec(path)
    with pytest.raises(InputError, match="does not exist"):
        load_spec(path.parent / "missing.toml")


def test_seeds_are_spawned_from_the_root(write_spec):
    spec = load_spec(write_spec())
    cells = plan_cells(spec)
    assert len(cells) == 3 * 2 * 3
    children = np.random.SeedSequence(spec.root_seed).spawn(3)
    expected = [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]
    assert sorted({c.seed for c in cells}) == sorted(expected)
    assert [replicate_seed(spec.root_seed, r) for r in range(3)] == expected
    # one seed per replicate, shared by every combination of the other factors
    assert {c.seed for c in cells if c.replicate == 1} == {expected[1]}
    assert len({c.key for c in cells}) == len(cells)
    assert plan_cells(spec) == cells


def test_sampled_factor_is_drawn_per_replicate(write_spec):
    path = write_spec(extra="[sampled]\nsize = [30, 50]\n").read_text()
    path = path.replace('x = [0.0, 1.0, 2.0]', 'x = [0.0]').replace("[sampled]\nsize",
                                                                     "[sampled]\nx")
    spec_file = write_spec(path.replace("{", "{{").replace("}", "}}"), name="s.toml")
    cells = plan_cells(load_spec(spec_file))
    by_rep = {}
    for c in cells:
        by_rep.setdefault(c.replicate, set()).add(c.factors["x"])
    assert all(len(v) == 1 and 30 <= next(iter(v)) <= 50 for v in by_rep.values())
