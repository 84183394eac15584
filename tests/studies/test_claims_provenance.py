"""Claims of the book on a page, provenance per cell, mixed code versions, --strict."""

from __future__ import annotations

import json
import shutil
import sqlite3

import pytest

from armpa_opt.cli.testing import run_installed
from armpa_opt.core.errors import ConfigError
from armpa_opt.core.provenance import code_id, provenance
from armpa_opt.studies import Store, load_spec, run_study
from armpa_opt.studies.claims import MixedCodeError
from armpa_opt.studies.report import UnexplainedClaimError, write_report

# The probe task: value = x + a noise drawn from the replicate's seed and the solver, the
# same at every x: x = 1 beats x = 0 by exactly 1 in every block (replicate, solver)
CLAIMS = """
[[claims]]
claim = "value ranking"
book = "0 best"
kind = "ranking"
metric = "value"
by = "x"
order = "0.0 > 1.0"
higher_is_better = true
{why}
[[claims]]
claim = "mean value of a"
book = "1.0"
kind = "interval"
metric = "value"
where = { solver = ["a"] }
by = ""
low = 0.0
high = 100.0
[[claims]]
claim = "seconds on the book's machine"
book = "3 s (MATLAB)"
kind = "value"
metric = "value"
verdict = "not comparable"
why = "another machine and language"
"""


def _spec_with(write_spec, why: str = ""):
    return write_spec(replicates=8, extra=CLAIMS.replace("{why}", why))


def test_every_cell_records_its_code_and_machine(write_spec, tmp_path):
    spec = load_spec(write_spec())
    run_study(spec, tmp_path / "s.sqlite")
    with Store.for_reading(tmp_path / "s.sqlite") as store:
        cells = store.cells()
    here = provenance()
    assert {c.code for c in cells} == {here["code"]} and here["code"] != "unrecorded"
    p = cells[0].provenance
    assert p["cores"] >= 1 and p["cpu"] and "numpy" in p["packages"]
    assert p["source_hash"] == here["source_hash"]
    if p["commit"]:  # in a git work tree: the commit, marked when tracked files differ
        assert code_id(p).startswith(p["commit"][:12])
        assert ("+dirty." in code_id(p)) == bool(p["dirty"])


def test_report_over_mixed_code_versions_needs_allow_mixed(write_spec, tmp_path):
    spec_file = write_spec()
    spec = load_spec(spec_file)
    store = tmp_path / "s.sqlite"
    run_study(spec, store)
    other = {**provenance(), "commit": "0" * 40, "dirty": False}
    conn = sqlite3.connect(store)
    conn.execute("UPDATE cells SET provenance = ? WHERE replicate = 0", (json.dumps(other),))
    conn.commit()
    conn.close()
    with pytest.raises(MixedCodeError, match="2 code versions.*--allow-mixed"):
        write_report(spec, store, tmp_path / "page.md")
    page = write_report(spec, store, tmp_path / "page.md", allow_mixed=True)
    text = page.read_text()
    assert "**This page mixes 2 code versions**" in text and "000000000000" in text
    res = run_installed("study", "report", str(spec_file), "--store", str(store),
                        "--out", str(tmp_path / "cli.md"))
    assert res.returncode != 0 and "--allow-mixed" in res.stderr
    assert "Traceback" not in res.stderr and not (tmp_path / "cli.md").exists()
    res = run_installed("study", "report", str(spec_file), "--store", str(store),
                        "--out", str(tmp_path / "cli.md"), "--allow-mixed")
    assert res.returncode == 0, res.stderr


def test_spec_declared_mixed_code_reports_the_reason_and_what_each_version_ran(
        write_spec, tmp_path):
    spec = load_spec(write_spec())
    store = tmp_path / "s.sqlite"
    run_study(spec, store)
    other = {**provenance(), "commit": "1" * 40, "dirty": False}
    conn = sqlite3.connect(store)
    conn.execute("UPDATE cells SET provenance = ? WHERE json_extract(factors, '$.solver') = 'b'",
                 (json.dumps(other),))
    conn.commit()
    conn.close()
    with pytest.raises(MixedCodeError):
        write_report(spec, store, tmp_path / "page.md")
    declared = spec.model_copy(update={"mixed_code": "solver b was re-run after a fix."})
    text = write_report(declared, store, tmp_path / "page.md").read_text()
    section = text.split("## Provenance")[1]
    assert "**This page mixes 2 code versions** (the spec's `mixed_code`): solver b was " \
           "re-run after a fix." in section
    rows = {r.split("|")[1].strip(): r.split("|")[3].strip()
            for r in section.splitlines() if r.startswith("| ") and "code (git" not in r}
    assert rows["111111111111"] == "solver: b (9)"  # 3 replicates x 3 levels of x
    assert [v for k, v in rows.items() if k != "111111111111"] == ["solver: a (9)"]
    # one version: no mixing is reported, whatever the spec declares
    single = tmp_path / "one.sqlite"
    run_study(spec, single)
    text = write_report(declared, single, tmp_path / "one.md").read_text()
    assert "mixes" not in text and "cells of" not in text


def test_claims_table_verdicts_and_strict(write_spec, tmp_path):
    spec_file = _spec_with(write_spec)
    spec = load_spec(spec_file)
    store = tmp_path / "s.sqlite"
    run_study(spec, store)
    page = write_report(spec, store, tmp_path / "page.md").read_text()
    section = page.split("## The book and this toolkit")[1].split("\n## ")[0]
    rows = {r.split("|")[1].strip(): [c.strip() for c in r.split("|")[2:-1]]
            for r in section.splitlines() if r.startswith("| ") and "claim |" not in r}
    book, ours, verdict, why = rows["value ranking"]
    assert verdict == "differs" and "**unexplained**" in why and "1.0 > 0.0" in why
    assert ours.startswith("2.0 (") and ours.index("1.0 (") < ours.index("0.0 (")
    assert rows["mean value of a"][2] == "agrees" and "[" in rows["mean value of a"][1]
    assert rows["seconds on the book's machine"][2] == "not comparable"
    with pytest.raises(UnexplainedClaimError, match="value ranking"):
        write_report(spec, store, tmp_path / "page.md", strict=True)
    # the same from the command line, over a project folder
    root = tmp_path / "root"
    (root / "studies").mkdir(parents=True)
    (root / "docs" / "results").mkdir(parents=True)
    shutil.copy(spec_file, root / "studies" / "probe_small.toml")
    shutil.copy(store, root / "docs" / "results" / "probe_small.sqlite")
    res = run_installed("docs", "build", "--root", str(root), "--strict")
    assert res.returncode != 0 and "value ranking" in res.stderr and "why" in res.stderr
    res = run_installed("docs", "build", "--root", str(root))
    assert res.returncode == 0, res.stderr
    # explained: strict passes and the page shows the why
    explained = _spec_with(write_spec, 'why = "the probe adds x by construction"')
    shutil.copy(explained, root / "studies" / "probe_small.toml")
    res = run_installed("docs", "build", "--root", str(root), "--strict")
    assert res.returncode == 0, res.stderr
    text = (root / "docs" / "studies" / "probe_small.md").read_text()
    assert "the probe adds x by construction (here: 1.0 > 0.0" in text


@pytest.mark.parametrize("bad, field", [
    ('[[claims]]\nclaim = "x"\nbook = "1"\nkind = "value"\nmetric = "value"\n', "verdict"),
    ('[[claims]]\nclaim = "x"\nbook = "1"\nkind = "value"\nmetric = "value"\n'
     'verdict = "differs"\n', "why"),
    ('[[claims]]\nclaim = "x"\nbook = "1"\nkind = "ranking"\nmetric = "value"\n'
     'order = "a > c"\n', "order"),
    ('[[claims]]\nclaim = "x"\nbook = "1"\nkind = "ranking"\nmetric = "value"\n'
     'order = "a > b"\nverdict = "agrees"\n', "verdict"),
    ('[[claims]]\nclaim = "x"\nbook = "1"\nkind = "interval"\nmetric = "nope"\nlow = 1\n',
     "metric"),
    ('[[claims]]\nclaim = "x"\nbook = "1"\nkind = "interval"\nmetric = "value"\n', "low"),
    ('[design]\nblocks = ["nope"]\n', "design.blocks"),
])
def test_bad_claims_are_refused_naming_the_field(write_spec, bad, field):
    spec_file = write_spec(extra=bad)
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        load_spec(spec_file)
