import json

import pytest


def run(args, capsys=None):
    from armpa_opt.cli.testing import run_installed as run_armpa

    p = run_armpa(*args)
    return p.returncode, p.stdout, p.stderr


def test_zermelo_json(capsys):
    code, out, err = run(["motion", "solve", "--solver", "nlp-ipopt", "--start", "0,0,50",
                          "--goal", "1000,0,50", "--speed", "2", "--current", "shear:k=0.002",
                          "--map", "none", "--kinematics", "crab", "--json"], capsys)
    assert code == 0, err
    row = json.loads(out)
    for key in ("solver", "status", "path_time", "length", "collision_free", "violations",
                "cost", "wall_time", "cpu_time", "evaluations"):
        assert key in row
    assert abs(row["path_time"] - 481.94) / 481.94 < 0.005
    assert row["violations"]["sway"] == 0.0


def test_scenario_with_plot(tmp_path, capsys):
    fig = tmp_path / "leg.png"
    code, out, err = run(["motion", "solve", "--solver", "pso", "--scenario", "ch6-s1",
                          "--seed", "1", "--plot", str(fig), "--3d"], capsys)
    assert code == 0, err
    assert fig.stat().st_size > 10_000


@pytest.mark.parametrize(
    "args, message",
    [
        (["--start", "8275,1485,30", "--goal", "5000,5000,30"], "start"),
        (["--start", "500,500,30", "--goal", "20000,500,30"], "outside the map"),
        (["--start", "0,0,30", "--goal", "0,0,30", "--map", "none"], "zero-length"),
        (["--start", "0,0,30", "--goal", "900,0,30", "--map", "none",
          "--current", "uniform:u=3"], "unreachable"),
        (["--start", "0,0,30", "--goal", "900,0,30", "--map", "none",
          "--current", "shear:k=abc"], "--current"),
        (["--start", "0,0,30", "--goal", "900,0,30", "--map", "none",
          "--current", "tide:k=1"], "--current"),
        (["--start", "0,0", "--goal", "900,0,30", "--map", "none"], "--start"),
        (["--solver", "nope", "--start", "0,0,30", "--goal", "900,0,30"], "'nope' is not one of"),
        (["--scenario", "ch9"], "--scenario"),
    ],
)
def test_bad_input_exits_cleanly(args, message, capsys):
    code, out, err = run(["motion", "solve", *args], capsys)
    assert code == 2
    assert message in err and "Traceback" not in err


def test_list_solvers():
    code, out, err = run(["motion", "solvers", "--json"])
    assert code == 0, err
    rows = json.loads(out)
    assert rows["nlp-ipopt"]["stochastic"] is True and rows["de"]["exact"] is False


def test_reachability_reference_as_a_user_runs_it():
    code, out, err = run(["motion", "solve", "--solver", "reachability", "--scenario", "ch6-s2",
                          "--seed", "2", "--json"])
    assert code == 0, err
    row = json.loads(out)
    assert row["status"] == "feasible" and row["feasible"]
    assert row["grid_resolution"] == 20.0 and row["unpolished_time"] == row["grid_time"]
    # the front (a relaxation) is within its discretisation error of the polished path
    assert abs(row["grid_time"] / row["path_time"] - 1) < 0.02
    assert row["reference_source"] in ("route", "straight") and row["n_ctrl"] >= 5


def test_reachability_refuses_the_book_kinematics_in_one_line():
    code, out, err = run(["motion", "solve", "--solver", "reachability", "--start", "0,0,30",
                          "--goal", "1500,0,30", "--map", "none", "--kinematics", "book"])
    assert code == 2 and "kinematics" in err and "Traceback" not in err
