"""A killed runner or worker loses at most the cells in flight; --resume runs exactly those."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import time

from armpa_opt.cli.testing import installed_script, run_installed
from armpa_opt.studies import Store, load_spec, plan_cells, run_study

from .conftest import stable_rows


def _count(path) -> int:
    try:
        conn = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5)
        try:
            return conn.execute("SELECT COUNT(*) FROM cells").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


def _slow_spec(write_spec, sleep: float = 0.15):
    text = write_spec().read_text().replace("[factors]", f"[options]\nsleep = {sleep}\n[factors]")
    return write_spec(text.replace("{", "{{").replace("}", "}}"), name="slow.toml")


def _runner_with_cells(spec_file, store, n: int, *args: str) -> subprocess.Popen:
    """``armpa study run`` in a subprocess, once it has stored ``n`` cells (or ended)."""
    proc = subprocess.Popen([str(installed_script()), "study", "run", str(spec_file),
                             "--store", str(store), *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while _count(store) < n and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    return proc


def test_sigkill_runner_then_resume(write_spec, tmp_path):
    spec_file = _slow_spec(write_spec)
    spec = load_spec(spec_file)
    store = tmp_path / "killed.sqlite"
    proc = _runner_with_cells(spec_file, store, 4)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    done = _count(store)
    assert 4 <= done < 18
    # the killed run is no longer "running, 0 cells": its process is gone
    res = run_installed("study", "status", "--store", str(store), "--json")
    (run,) = json.loads(res.stdout)["runs"]
    assert run["status"] == "interrupted" and run["cells_run"] == done, run
    res = run_installed("study", "status", "--store", str(store))
    assert f"interrupted, {done} cells" in res.stdout
    # not resumed: a clear refusal, nothing lost
    res = run_installed("study", "run", str(spec_file), "--store", str(store))
    assert res.returncode == 2 and "--resume" in res.stderr
    res = run_installed("study", "run", str(spec_file), "--store", str(store), "--resume")
    assert res.returncode == 0, res.stderr
    assert f"ran {18 - done} cells" in res.stdout
    with Store.for_reading(store) as s:
        keys = [c.key for c in s.cells()]
        first = s.runs()[0]
        raw = s.conn.execute("SELECT status FROM runs WHERE id = ?", (first["id"],)).fetchone()
    assert sorted(keys) == sorted(c.key for c in plan_cells(spec))  # each cell once
    assert first["status"] == raw[0] == "interrupted"  # written when the resume took over
    run_study(spec, tmp_path / "clean.sqlite")
    assert stable_rows(store) == stable_rows(tmp_path / "clean.sqlite")


def test_killed_pool_worker_is_replaced_and_its_cells_rerun(write_spec, tmp_path):
    marker = tmp_path / "killed-once"
    text = write_spec().read_text().replace(
        "[factors]", f'[options]\nkill_marker = "{marker}"\nkill_key = 1.0\n[factors]')
    spec = load_spec(write_spec(text.replace("{", "{{").replace("}", "}}"), name="k.toml"))
    summary = run_study(spec, tmp_path / "k.sqlite", workers=2)
    assert marker.exists()  # a worker really died
    assert summary.complete and summary.run == 18 and summary.failed == 0
    clean = load_spec(write_spec())
    run_study(clean, tmp_path / "clean.sqlite")
    assert stable_rows(tmp_path / "k.sqlite") == stable_rows(tmp_path / "clean.sqlite")


def test_two_runners_on_one_store(write_spec, tmp_path):
    # 18 cells of 0.6 s: the first runner is still writing when the second starts, even
    # when a loaded machine takes seconds to start the second process
    spec_file = _slow_spec(write_spec, sleep=0.6)
    store = tmp_path / "shared.sqlite"
    proc = _runner_with_cells(spec_file, store, 1)
    second = run_installed("study", "run", str(spec_file), "--store", str(store), "--resume")
    assert second.returncode == 2
    assert f"being written by another runner (pid {proc.pid}" in second.stderr
    assert proc.wait(timeout=120) == 0
    with Store.for_reading(store) as s:
        keys = [c.key for c in s.cells()]
    assert len(keys) == len(set(keys)) == 18


def test_sigterm_closes_the_run_record_and_the_lease(write_spec, tmp_path):
    from armpa_opt.studies.report import _timing

    spec_file = _slow_spec(write_spec)
    store = tmp_path / "term.sqlite"
    proc = _runner_with_cells(spec_file, store, 3)
    os.kill(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=30) != 0
    done = _count(store)
    with Store.for_reading(store) as s:
        run = s.runs()[-1]
        timing = _timing(s)
    assert run["status"] == "interrupted" and run["cells_run"] == done and done >= 3
    assert f"{done} cells run in 1 run(s)" in timing
    # the lease is free at once: --resume runs the rest without waiting for a stale lease
    res = run_installed("study", "run", str(spec_file), "--store", str(store), "--resume")
    assert res.returncode == 0, res.stderr
    assert f"ran {18 - done} cells" in res.stdout


def _children(pid: int) -> set[int]:
    from pathlib import Path

    kids = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            kids.add(int(stat.parent.name))
    return kids


def test_pool_workers_end_with_a_killed_runner(write_spec, tmp_path):
    from pathlib import Path

    import pytest

    if not Path("/proc/self/stat").exists():
        pytest.skip("needs /proc to find the pool's worker processes")
    spec_file = _slow_spec(write_spec)
    store = tmp_path / "pool.sqlite"
    proc = _runner_with_cells(spec_file, store, 2, "--workers", "2")

    def cmdline(pid: int) -> str:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")

    workers = {k for k in _children(proc.pid) if "multiprocessing" in cmdline(k)}
    assert workers, "the pool's workers were not found"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and any(Path(f"/proc/{w}").exists() for w in workers):
        time.sleep(0.2)
    alive = [w for w in workers if Path(f"/proc/{w}").exists()
             and "Z" not in Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1].split()[0]]
    assert not alive, f"workers {alive} outlived their runner"


def test_a_stop_inside_compiled_code_is_an_interruption_not_a_failed_cell(monkeypatch):
    """SIGTERM (as KeyboardInterrupt) arriving in a numba kernel surfaces as a SystemError.

    The cell must not be stored as an error: ``execute_cell`` re-raises the interrupt.
    """
    import pytest

    from armpa_opt.studies.execute import execute_cell
    from armpa_opt.studies.tasks import TASKS
    from armpa_opt.studies.tasks.base import CellInput

    probe = TASKS.get("probe")

    def stopped(cell):
        try:
            raise KeyboardInterrupt("signal 15")
        except KeyboardInterrupt:
            try:  # what the dispatcher of a compiled function raises on top of it
                raise SystemError("CPUDispatcher(<function k>) returned a result with an "
                                  "exception set")
            except SystemError as inner:
                raise SystemError("returned a result with an exception set") from inner

    cell = CellInput(task="probe", key="k", seed=1, factors={"x": 1.0})
    assert execute_cell(cell)["status"] == "ok"
    monkeypatch.setattr(probe, "run", classmethod(lambda cls, c: stopped(c)))
    with pytest.raises(KeyboardInterrupt, match="signal 15"):
        execute_cell(cell)
    monkeypatch.setattr(probe, "run", classmethod(lambda cls, c: (_ for _ in ()).throw(
        SystemError("a genuine failure"))))
    out = execute_cell(cell)
    assert out["status"] == "error" and "genuine failure" in out["message"]


def test_a_stopped_pool_runner_does_not_wait_for_its_running_cells(write_spec, tmp_path):
    """SIGTERM to a runner whose workers are in the middle of long cells: the runner
    ends without running them (and the cells queued behind them) to the end, and its
    workers end with it."""
    from pathlib import Path

    import pytest

    if not Path("/proc/self/stat").exists():
        pytest.skip("needs /proc to find the pool's worker processes")
    spec_file = _slow_spec(write_spec, sleep=60.0)
    store = tmp_path / "stop.sqlite"
    proc = _runner_with_cells(spec_file, store, 0, "--workers", "2")

    def cmdline(pid: int) -> str:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")

    deadline = time.monotonic() + 60
    workers: set[int] = set()
    while time.monotonic() < deadline and len(workers) < 2:
        workers = {k for k in _children(proc.pid) if "spawn_main" in cmdline(k)}
        time.sleep(0.2)
    assert len(workers) == 2, "the pool's workers were not found"
    time.sleep(3.0)  # the workers take their first cells (60 s each)
    os.kill(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=30) != 0  # well before the first cell could end
    assert _count(store) == 0
    alive = [w for w in workers if Path(f"/proc/{w}").exists()
             and "Z" not in Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1].split()[0]]
    assert not alive, f"workers {alive} outlived the stopped runner"
