"""Reports, export and the ``armpa study`` / ``armpa docs`` commands (installed script)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from armpa_opt.cli.testing import run_installed
from armpa_opt.studies import load_spec, run_study
from armpa_opt.studies.report import write_report


def test_report_regenerates_from_a_store(write_spec, tmp_path):
    spec_file = write_spec()
    spec = load_spec(spec_file)
    run_study(spec, tmp_path / "s.sqlite")
    page = write_report(spec, tmp_path / "s.sqlite", tmp_path / "docs" / "probe.md")
    text = page.read_text()
    assert "| solver | metric | n | median | IQR | mean ± 95 % CI |" in text
    assert text.count("| a | value | 9 |") == 1 and "| b | noise | 9 |" in text
    assert "| value | a > b |" in text and "Friedman p (blocks)" in text
    assert (tmp_path / "docs" / "probe" / "value.png").stat().st_size > 1000
    assert (tmp_path / "docs" / "probe" / "history.png").is_file()
    assert "18 cells completed, 0 failed, of 18" in text
    again = write_report(spec, tmp_path / "s.sqlite", tmp_path / "docs" / "again.md")
    assert again.read_text().replace("again", "probe") == text


def test_cli_run_status_export_report(write_spec, tmp_path):
    spec_file = write_spec()
    store = tmp_path / "s.sqlite"
    res = run_installed("study", "run", str(spec_file), "--store", str(store), "--workers", "2",
                        "--json")
    assert res.returncode == 0, res.stderr
    facts = json.loads(res.stdout)
    assert facts["run"] == 18 and facts["complete"]
    res = run_installed("study", "run", str(spec_file), "--store", str(store))
    assert res.returncode == 0 and "nothing to run" in res.stdout
    res = run_installed("study", "status", "--store", str(store), "--spec", str(spec_file),
                        "--json")
    status = json.loads(res.stdout)
    assert status["ok"] == 18 and status["missing"] == 0 and status["writer"] is None
    for fmt in ("csv", "parquet"):
        out = tmp_path / f"rows.{fmt}"
        res = run_installed("study", "export", "--store", str(store), "--format", fmt,
                            "--out", str(out))
        assert res.returncode == 0, res.stderr
        df = pd.read_csv(out) if fmt == "csv" else pd.read_parquet(out)
        assert len(df) == 18 and {"solver", "x", "seed", "status", "value"} <= set(df.columns)
    res = run_installed("study", "report", str(spec_file), "--store", str(store), "--out",
                        str(tmp_path / "page.md"))
    assert res.returncode == 0 and "## Summary" in (tmp_path / "page.md").read_text()


@pytest.mark.parametrize("args, message", [
    (["study", "run", "nope.toml"], "study spec does not exist"),
    (["study", "status", "--store", "nowhere.sqlite"], "store does not exist"),
    (["study", "run", "SPEC", "--store", "no/such/dir/s.sqlite"], "does not exist"),
    (["study", "run", "SPEC", "--executor", "spark"], "'spark' is not one of"),
    (["study", "run", "BAD"], "factors.solver[1]: unknown mission solver 'simplex'"),
    (["study", "run", "SPEC", "--only", "solver"], "--only: expected FACTOR=LEVEL"),
    (["study", "run", "SPEC", "--only", "solver=z"], "--only: factor solver has no level z"),
])
def test_cli_bad_input_is_one_error_line(write_spec, tmp_path, args, message):
    spec_file = write_spec()
    bad = write_spec('name = "b"\ntitle = "b"\ntask = "mission_solve"\nmetrics = ["cost"]\n'
                     '[factors]\nsolver = ["de", "simplex"]\n', name="bad.toml")
    args = [str(spec_file) if a == "SPEC" else str(bad) if a == "BAD" else a for a in args]
    res = run_installed(*args, cwd=tmp_path)
    assert res.returncode == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), res.stderr
    assert message in lines[0]


def _project(write_spec, tmp_path):
    """A project folder with the probe study run into docs/results and zermelo not run."""
    root = tmp_path / "project"
    (root / "studies").mkdir(parents=True)
    (root / "docs" / "results").mkdir(parents=True)
    spec_file = shutil.copy(write_spec(), root / "studies" / "probe_small.toml")
    shutil.copy(Path("studies") / "zermelo.toml", root / "studies" / "zermelo.toml")
    run_study(load_spec(spec_file), root / "docs" / "results" / "probe_small.sqlite")
    return root


def test_docs_build_regenerates_pages_from_committed_stores(write_spec, tmp_path):
    root = _project(write_spec, tmp_path)
    res = run_installed("docs", "build", "--root", str(root))
    assert res.returncode == 0, res.stderr
    index = (root / "docs" / "studies" / "index.md").read_text()
    assert "[probe](probe_small.md)" in index and "not run yet" in index
    assert "## Summary" in (root / "docs" / "studies" / "probe_small.md").read_text()


def test_docs_build_splices_study_tables_into_hand_written_pages(write_spec, tmp_path):
    from armpa_opt.core.errors import InputError
    from armpa_opt.studies.pages import build_pages, splice_tables

    root = _project(write_spec, tmp_path)
    page = root / "docs" / "loop.md"
    page.write_text("# Loop\n\nBefore.\n\n<!-- study-table: probe_small 1 -->\nstale 42\n"
                    "<!-- end study-table -->\n\n<!-- study-table: zermelo 1 -->\n"
                    "<!-- end study-table -->\n\nAfter.\n", encoding="utf-8")
    assert page in build_pages(root)
    text = page.read_text()
    assert "stale 42" not in text and text.startswith("# Loop\n\nBefore.")
    assert text.rstrip().endswith("After.")
    assert "| solver |" in text and "(18 cells)" in text  # the probe's summary table
    assert "Study `zermelo` not run yet" in text
    assert not splice_tables(page, root)  # regenerating again changes nothing
    page.write_text("<!-- study-table: probe_small 9 -->\n<!-- end study-table -->\n")
    with pytest.raises(InputError, match="probe_small has 2 tables, not 9"):
        splice_tables(page, root)


def test_listing_table_has_a_row_per_group_and_columns_per_level(write_spec, tmp_path):
    from armpa_opt.core.errors import ConfigError
    from armpa_opt.studies.store import Store

    extra = ('[[tables]]\nkind = "listing"\nmetrics = ["value"]\nby = ["x"]\n'
             'columns = "solver"\nsort = "value"\n')
    spec = load_spec(write_spec(extra=extra))
    run_study(spec, tmp_path / "s.sqlite")
    text = write_report(spec, tmp_path / "s.sqlite", tmp_path / "p.md").read_text()
    assert "| x | a: value | b: value |" in text
    with Store.for_reading(tmp_path / "s.sqlite") as store:
        cells = [c for c in store.cells() if c.factors["solver"] == "a" and c.factors["x"] == 1.0]
    values = sorted(c.metrics["value"] for c in cells)
    row = next(line for line in text.splitlines() if line.startswith("| 1 |"))
    assert f"[{values[0]:.4g}–{values[-1]:.4g}]" in row  # median [range] over the replicates
    bad = extra.replace('sort = "value"', 'sort = "nope"')
    with pytest.raises(ConfigError, match="sort"):
        load_spec(write_spec(extra=bad, name="bad.toml"))
