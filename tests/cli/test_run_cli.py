"""``armpa run`` as a user runs it."""

import json
import textwrap

import pytest

SMALL = textwrap.dedent(
    """
    seed = 4
    [network]
    nodes_min = 12
    nodes_max = 14
    n_tasks = 10
    budget = 9000.0
    [loop]
    samples = 40
    update_period = 300.0
    [solvers]
    mission = "de"
    motion = "de"
    [solvers.mission_options]
    pop_size = 20
    iterations = 15
    [solvers.motion_options]
    pop_size = 16
    iterations = 12
    [world.map]
    source = "synthetic"
    width_km = 5.0
    height_km = 5.0
    land_fraction = 0.08
    [world.current]
    kind = "uniform"
    u = 0.2
    v = 0.1
    [world.obstacles]
    n_static = 0
    n_buoyant = 0
    """
)


def armpa(*args, cwd=None):
    from armpa_opt.cli.testing import run_installed as run_armpa

    return run_armpa(*args, cwd=cwd)


def test_run_writes_table_figure_and_json(tmp_path):
    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL)
    out = tmp_path / "out"
    proc = armpa("run", "--config", str(cfg), "--out", str(out), "--json")
    assert "Traceback" not in proc.stderr
    data = json.loads(proc.stdout)
    saved = json.loads((out / "mission.json").read_text())
    # the printed row and the saved record tell the same mission
    for key in ("success", "route", "route_time", "budget", "remaining", "tasks", "weight",
                "mission_replans", "motion_replans", "collisions", "total_cost"):
        assert data[key] == saved[key], key
    assert data["remaining"] == pytest.approx(data["budget"] - data["route_time"])
    kinds = [e["kind"] for e in data["events"]]
    assert kinds.count("mission_replan") == data["mission_replans"]
    assert kinds.count("collision") == data["collisions"]
    assert kinds[-1] == ("success" if data["success"] else "failure")
    assert proc.returncode == (0 if data["success"] else 1)
    assert data["route_time"] <= data["budget"] or not data["success"]
    assert (out / "mission.png").stat().st_size > 10_000
    assert "Resultant route" in (out / "table_7_1.md").read_text()
    assert data["events"][0]["kind"] == "mission_plan"


@pytest.mark.parametrize(
    "args, needle",
    [
        (["run", "--mission-solver", "cplex"], "'cplex' is not one of"),
        (["run", "--motion-solver", "rrt"], "'rrt' is not one of"),
        (["run", "--config", "missing.toml"], "missing.toml: file does not exist"),
    ],
)
def test_run_bad_input_gives_one_clear_error(args, needle, tmp_path):
    proc = armpa(*args, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert proc.returncode == 2
    assert needle in proc.stderr and "Traceback" not in proc.stderr


def test_run_config_with_budget_too_small(tmp_path):
    cfg = tmp_path / "tight.toml"
    cfg.write_text(SMALL.replace("budget = 9000.0", "budget = 5.0"))
    proc = armpa("run", "--config", str(cfg), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    assert "budget" in proc.stderr and "Traceback" not in proc.stderr


def test_run_config_with_misspelt_key(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(SMALL.replace("nodes_min", "node_min"))
    proc = armpa("run", "--config", str(cfg), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    assert "node_min" in proc.stderr and "Traceback" not in proc.stderr
