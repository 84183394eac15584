"""The runner and store: local and Dask give the same rows, failures are rows, refusals."""

from __future__ import annotations

import os
import sqlite3

import pytest

from armpa_opt.core.errors import InputError
from armpa_opt.studies import Store, StoreBusyError, load_spec, plan_cells, run_study

from .conftest import stable_rows


def test_local_pool_and_inline_give_identical_rows(write_spec, tmp_path):
    spec = load_spec(write_spec())
    one = run_study(spec, tmp_path / "one.sqlite")
    two = run_study(spec, tmp_path / "two.sqlite", workers=2)
    assert one.run == two.run == len(plan_cells(spec)) == 18
    assert stable_rows(tmp_path / "one.sqlite") == stable_rows(tmp_path / "two.sqlite")
    with Store.for_reading(tmp_path / "two.sqlite") as store:
        pids = {c.row["pid"] for c in store.cells()}
        meta = store.meta()
    assert len(pids) >= 1 and os.getpid() not in pids
    assert meta["study"] == "probe_small" and meta["spec_hash"] == spec.spec_hash()


def test_dask_local_cluster_gives_identical_rows(write_spec, tmp_path):
    pytest.importorskip("distributed")
    spec = load_spec(write_spec())
    run_study(spec, tmp_path / "local.sqlite")
    summary = run_study(spec, tmp_path / "dask.sqlite", workers=2, executor="dask")
    assert summary.run == 18 and summary.complete
    assert stable_rows(tmp_path / "local.sqlite") == stable_rows(tmp_path / "dask.sqlite")
    with Store.for_reading(tmp_path / "dask.sqlite") as store:
        assert store.runs()[-1]["executor"] == "dask"


def test_failing_cell_is_a_row_and_the_study_completes(write_spec, tmp_path):
    text = write_spec().read_text().replace('x = [0.0, 1.0, 2.0]', 'x = [0.0, 1.0, 2.0]\n'
                                            'fail = [false, true]')
    spec = load_spec(write_spec(text.replace("{", "{{").replace("}", "}}"), name="f.toml"))
    summary = run_study(spec, tmp_path / "f.sqlite")
    assert summary.run == 36 and summary.failed == 18 and summary.complete
    with Store.for_reading(tmp_path / "f.sqlite") as store:
        cells = store.cells()
    errors = [c for c in cells if c.status == "error"]
    assert len(errors) == 18 and all(c.factors["fail"] for c in errors)
    assert all(c.message.startswith("ValueError: probe failure requested") for c in errors)
    again = run_study(spec, tmp_path / "f.sqlite")
    assert again.run == 0 and "18 errors" in again.message
    retry = run_study(spec, tmp_path / "f.sqlite", resume=True, retry_errors=True)
    assert retry.run == 18


def test_finished_study_does_nothing_unless_forced(write_spec, tmp_path):
    spec = load_spec(write_spec())
    store = tmp_path / "s.sqlite"
    run_study(spec, store, limit=5)
    with pytest.raises(InputError, match="has 5 of 18 cells.*--resume"):
        run_study(spec, store)
    assert run_study(spec, store, resume=True).run == 13
    assert run_study(spec, store).run == 0
    before = stable_rows(store)
    assert run_study(spec, store, force=True).run == 18
    assert stable_rows(store) == before


def test_store_of_another_spec_version_is_refused_unless_forced(write_spec, tmp_path):
    store = tmp_path / "s.sqlite"
    run_study(load_spec(write_spec()), store)
    other = load_spec(write_spec(replicates=4, name="other.toml"))
    with pytest.raises(InputError, match="written by another version of study 'probe_small'"
                       ".*--force"):
        run_study(other, store)
    with Store.for_reading(store) as s:
        assert len(s.cells()) == 18  # nothing lost
    assert run_study(other, store, force=True).run == 24


def test_missing_or_read_only_store_folder(write_spec, tmp_path, monkeypatch):
    spec = load_spec(write_spec())
    with pytest.raises(InputError, match="folder .*missing.* does not exist"):
        run_study(spec, tmp_path / "missing" / "s.sqlite")
    ro = tmp_path / "ro"
    ro.mkdir()
    run_study(spec, ro / "s.sqlite", limit=4)
    ro.chmod(0o555)
    try:
        if os.geteuid() == 0:  # root writes anyway: make the folder look read-only
            real = os.access
            monkeypatch.setattr("armpa_opt.studies.store.os.access",
                                lambda p, m: False if str(p) == str(ro) else real(p, m))
        with pytest.raises(InputError, match="is not writable"):
            run_study(spec, ro / "s.sqlite", resume=True)
        with Store.for_reading(ro / "s.sqlite") as s:  # the finished rows are still there
            assert len(s.cells()) == 4
    finally:
        ro.chmod(0o755)
    with pytest.raises(InputError, match="store does not exist"):
        Store.for_reading(tmp_path / "none.sqlite")
    bad = tmp_path / "bad.sqlite"
    bad.write_text("not a database")
    with pytest.raises(InputError, match="cannot be used as a study store"):
        run_study(spec, bad)


def test_second_runner_is_refused_while_the_first_holds_the_lease(write_spec, tmp_path):
    spec = load_spec(write_spec())
    path = tmp_path / "s.sqlite"
    first = Store.for_writing(path)
    first.acquire(executor="local", workers=1)
    first.bind_spec(spec, quick=False, force=False)
    with pytest.raises(StoreBusyError, match=f"pid {os.getpid()} on .*wait for it"):
        run_study(spec, path)
    cell = plan_cells(spec)[0]
    first.write(cell, {"status": "ok", "message": "", "row": {"value": 1.0},
                       "cpu_time": 0.0, "wall_time": 0.0}, spec.metrics, spec.spec_hash())
    # a lease taken over (e.g. after a stale heartbeat) stops the old writer
    conn = sqlite3.connect(path)
    conn.execute("UPDATE lease SET token = 'someone-else'")
    conn.commit()
    conn.close()
    with pytest.raises(StoreBusyError, match="lost its lease"):
        first.write(plan_cells(spec)[1], {"status": "ok", "message": "", "row": {},
                                          "cpu_time": 0.0, "wall_time": 0.0},
                    spec.metrics, spec.spec_hash())
    first.close()
    with Store.for_reading(path) as s:
        assert [c.key for c in s.cells()] == [cell.key]


def test_lease_of_a_dead_runner_is_taken_over(write_spec, tmp_path):
    spec = load_spec(write_spec())
    path = tmp_path / "s.sqlite"
    run_study(spec, path, limit=3)
    conn = sqlite3.connect(path)
    conn.execute("INSERT INTO lease VALUES (1, 99, ?, ?, 'dead', 0)",
                 (Store.for_reading(path).host, 2**22 + 12345))
    conn.commit()
    conn.close()
    assert run_study(spec, path, resume=True).run == 15


def test_only_filter_runs_the_rows_of_a_full_run_and_resume_fills_the_rest(write_spec, tmp_path):
    from armpa_opt.core.errors import ConfigError

    spec = load_spec(write_spec())
    full, part = tmp_path / "full.sqlite", tmp_path / "part.sqlite"
    run_study(spec, full)
    first = run_study(spec, part, only={"solver": ["b"], "x": [0.0, 2.0]})
    assert first.run == first.total == 6  # 3 replicates x 1 solver x 2 levels of x
    rows_full, rows_part = stable_rows(full), stable_rows(part)
    assert set(rows_part) < set(rows_full)
    assert all(rows_part[k] == rows_full[k] for k in rows_part)
    assert run_study(spec, part, resume=True).run == 12
    assert stable_rows(part) == rows_full
    with pytest.raises(ConfigError, match="no factor 'solverr'"):
        plan_cells(spec, only={"solverr": ["a"]})
    with pytest.raises(ConfigError, match="factor solver has no level c; its levels: a, b"):
        plan_cells(spec, only={"solver": ["a", "c"]})
