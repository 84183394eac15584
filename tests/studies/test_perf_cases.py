"""The perf study: its cases run as cells, and its page is rendered from the store."""

import pytest

from armpa_opt.studies.tasks import perf_cases as perf


def test_render_is_separate_from_measuring():
    rows = [perf._row("path cost", "compiled", "µs/path", [1.0, 2.0, 3.0], "≤ 20")]
    page = perf.render(rows, {"cores": "2"})
    assert "| path cost | compiled | 2 | 1.5–2.5 | µs/path | 3 | ≤ 20 |" in page


def test_study_cases_render_the_page_from_a_store(tmp_path):
    from armpa_opt.studies import load_spec, run_study

    spec = load_spec("perf", quick=True)
    assert set(spec.factors["case"]) <= set(perf.list_cases())
    store = tmp_path / "perf.sqlite"
    assert run_study(spec, store).complete
    from armpa_opt.studies.tasks import TASKS

    path, text = TASKS.get("perf").docs_page(store)
    assert path == "performance.md" and "armpa docs build" in text and "## Machine" in text
    for row in ("path cost", "priority decoding", "mission solvers"):
        assert f"| {row} |" in text
    merged = {(r["row"], r["variant"]): r for r in perf.rows_from_store(store)}
    speedup = merged[("path cost", "speed-up (numpy/compiled)")]
    assert speedup["n"] == 1 and speedup["median"] > 1.0  # compiled beats numpy
    assert merged[("path cost", "max relative difference")]["median"] <= 1e-9


def test_unknown_case_is_refused():
    with pytest.raises(ValueError, match="unknown perf case 'nope'; known: path_cost"):
        perf.run_case("nope", seed=1)


def test_perf_spec_with_an_unknown_case_names_the_field(tmp_path):
    from armpa_opt.core.errors import ConfigError
    from armpa_opt.studies import load_spec

    bad = tmp_path / "p.toml"
    bad.write_text('name = "p"\ntitle = "p"\ntask = "perf"\nmetrics = ["headline"]\n'
                   '[factors]\ncase = ["decode", "warp"]\n', encoding="utf-8")
    with pytest.raises(ConfigError, match=r"factors.case\[1\].*unknown perf case 'warp'"):
        load_spec(bad)


def test_child_peak_memory_is_the_childs_own():
    # a child started straight from a large process reports that process's peak in its
    # ru_maxrss; the launcher keeps the figure the child's own
    import sys

    big = bytearray(300 * 1024 * 1024)
    big[::4096] = b"1" * len(big[::4096])  # resident, not only reserved
    _, _, small = perf._child([sys.executable, "-c", "pass"])
    _, _, large = perf._child([sys.executable, "-c", "x = bytearray(150 * 2**20); "
                               "x[::4096] = b'1' * len(x[::4096])"])
    del big
    assert small < 100.0
    assert 150.0 < large < 300.0


def test_a_childs_output_is_kept_when_asked_and_its_accounting_is_its_own():
    import sys

    from armpa_opt.studies.tasks.perf_cases import _child_output

    code = "import json; x = sum(i * i for i in range(300_000)); print(json.dumps({'x': x}))"
    cpu, wall, rss, out = _child_output([sys.executable, "-c", code])
    assert out.strip() == f'{{"x": {sum(i * i for i in range(300_000))}}}'
    assert 0 < cpu <= wall * 1.5 + 0.05 and rss > 1


def test_page_names_the_machine_of_the_store_not_of_the_rebuild():
    # the page is rebuilt on other machines (CI): its machine line comes from the cells
    from armpa_opt.studies.store import Store

    shipped = perf.machine_from_store(perf.Path(__file__).parents[2] / "docs/results/perf.sqlite")
    assert shipped["cores"] == "2" and shipped["processor"] != "?"
    assert "(" in shipped["armpa_opt"]  # the commit that measured it
    with Store.for_reading(perf.Path(__file__).parents[2] / "docs/results/perf.sqlite") as s:
        commits = {c.code for c in s.cells()}
    assert len(commits) == 1 and next(iter(commits)) in shipped["armpa_opt"]
