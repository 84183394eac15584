"""`armpa mission` run as a user would: a subprocess per command."""

import json
import subprocess
from pathlib import Path

import pytest

DATA = Path(__file__).parents[1] / "mission" / "data"


def run(*args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    from armpa_opt.cli.testing import run_installed as run_armpa

    return run_armpa("mission", *args, timeout=timeout)


def check_clean_error(p: subprocess.CompletedProcess, match: str) -> None:
    assert p.returncode == 2, p.stderr
    assert "error:" in p.stderr and match in p.stderr
    assert "Traceback" not in p.stderr + p.stdout


def test_generate_then_solve_json_and_plot(tmp_path):
    out = tmp_path / "net.json"
    p = run("generate", "--nodes", "30", "--network-seed", "3", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert json.loads(out.read_text())["budget"] == 3.42e4
    png = tmp_path / "route.png"
    p = run("solve", "--solver", "milp-cpsat", "--network", str(out), "--json", "--plot", str(png))
    assert p.returncode == 0, p.stderr
    row = json.loads(p.stdout)
    for key in (
        "solver",
        "status",
        "route",
        "weight",
        "tasks",
        "route_time",
        "budget",
        "cost",
        "bound",
        "gap",
        "wall_time",
        "cpu_time",
    ):
        assert key in row
    assert row["status"] == "optimal" and row["route"][0] != row["route"][-1]
    assert png.stat().st_size > 10_000


def test_solve_generated_with_table():
    p = run("solve", "--solver", "de", "--nodes", "30", "--seed", "1", "--objective", "book")
    assert p.returncode == 0, p.stderr
    assert "route_time" in p.stdout and "feasible" in p.stdout


def test_solve_orienteering_json():
    p = run(
        "solve",
        "--solver",
        "milp-cvxpy",
        "--orienteering",
        str(DATA / "tsiligirides_2.txt"),
        "--budget",
        "20",
        "--json",
    )
    assert p.returncode == 0, p.stderr
    row = json.loads(p.stdout)  # one clean JSON line (no backend banner)
    assert row["weight"] == 200 and row["status"] == "optimal" and row["budget"] == 20


def test_infeasible_budget_is_a_status():
    p = run(
        "solve",
        "--solver",
        "milp-cpsat",
        "--orienteering",
        str(DATA / "tsiligirides_2.txt"),
        "--budget",
        "0.5",
        "--json",
    )
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["status"] == "infeasible"


def test_list_solvers():
    p = run("solvers", "--json")
    assert p.returncode == 0 and "milp-cpsat" in json.loads(p.stdout)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (("solve", "--solver", "simplex", "--nodes", "30"), "is not one of 'bbo'"),
        (("solve", "--solver", "brute-force", "--nodes", "30"), "at most 12"),
        (("solve", "--solver", "milp-cpsat", "--nodes", "30", "--objective", "book"), "objective"),
        (("solve", "--solver", "de", "--nodes", "2"), "n_nodes"),
        (("solve", "--solver", "de", "--nodes", "30", "--budget", "nan"), "budget"),
        (("solve", "--solver", "de", "--nodes", "30", "--time-limit", "-1"), "--time-limit"),
        (("solve", "--orienteering", str(DATA / "README.md")), "line 1"),
        (("solve", "--network", str(DATA / "missing.json")), "missing.json"),
    ],
)
def test_bad_input_gives_a_clean_error(args, match):
    check_clean_error(run(*args), match)


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("{broken", "not valid JSON"),
        (
            '{"nodes": [[0,0,0],[1,0,0],[2,0,0]], "edges": [{"u":0,"v":1}], "start": 0, "end": 2}',
            "not connected",
        ),
        (
            '{"nodes": [[0,0,0],[1,0,0]], "edges": [{"u":0,"v":1}], "start": 0, "end": 9}',
            "not in the network",
        ),
        (
            '{"nodes": [[0,0,0],[1,0,0]], "edges": [{"u":0,"v":1,"task":{"priority":2,'
            '"risk":5,"duration":-4}}], "start": 0, "end": 1}',
            "duration",
        ),
        ('{"nodes": [[0,0,0],[NaN,0,0]], "edges": [{"u":0,"v":1}], "start": 0, "end": 1}', "NaN"),
    ],
)
def test_bad_network_files(tmp_path, content, match):
    f = tmp_path / "bad.json"
    f.write_text(content)
    check_clean_error(run("solve", "--solver", "de", "--network", str(f)), match)


def test_oplib_file_with_branch_and_cut_and_memetic(tmp_path):
    """An OPLib file as a user has it: milp-bc proves it, de-ls returns a tour within the limit."""
    from armpa_opt.mission.tsplib import check_tour, load_oplib, oplib_path, oplib_reference

    src = oplib_path("att48-gen2")
    path = tmp_path / "att48.oplib"
    path.write_text(src.read_text())
    net = load_oplib(path)
    ea4op = check_tour(net, oplib_reference("att48-gen2").route).score
    p = run("solve", "--network", str(path), "--solver", "milp-bc", "--json",
            "--time-limit", "120")
    assert p.returncode == 0, p.stderr
    bc = json.loads(p.stdout)
    assert bc["status"] == "optimal" and bc["bound"] == pytest.approx(bc["weight"])
    assert bc["weight"] >= ea4op and bc["cpu_time"] > 0  # never below a known tour
    assert bc["route"][0] == bc["route"][-1] == net.start
    assert check_tour(net, bc["route"]).score == bc["weight"]
    p = run("solve", "--network", str(path), "--solver", "de-ls", "--json", "--seed", "3")
    assert p.returncode == 0, p.stderr
    de = json.loads(p.stdout)
    chk = check_tour(net, de["route"])
    assert chk.feasible and chk.cost <= net.budget and chk.score == de["weight"]
    assert de["weight"] <= bc["weight"]
    # a bundled instance by name, and a broken file named by its field
    p = run("solve", "--orienteering", "att48-gen2", "--solver", "knapsack-bound", "--json")
    assert p.returncode == 0 and json.loads(p.stdout)["bound"] >= bc["weight"] - 1e-9
    bad = tmp_path / "bad.oplib"
    bad.write_text(src.read_text().replace("EDGE_WEIGHT_TYPE : ATT", "EDGE_WEIGHT_TYPE : XRAY"))
    check_clean_error(run("solve", "--network", str(bad), "--solver", "de"), "EDGE_WEIGHT_TYPE")


def test_corpus_builds_networks_with_proven_optima(tmp_path):
    from armpa_opt.mission.corpus import load_corpus

    out = tmp_path / "corpus.json"
    p = run("corpus", "--out", str(out), "--sizes", "12", "--time-limit", "10")
    assert p.returncode == 0, p.stderr
    built = json.loads(out.read_text())
    assert len(built["networks"]) == 1 and built["networks"][0]["instances"]
    for inst in load_corpus(out):  # each optimum is what CP-SAT proves again
        from armpa_opt.mission.solvers import get_solver

        res = get_solver("milp-cpsat").solve(inst.network())
        assert res.status.value == "optimal" and res.objective == pytest.approx(inst.optimum)
    check_clean_error(run("corpus", "--out", str(out), "--sizes", "2"), "--sizes")
