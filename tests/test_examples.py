"""The scripts in docs/examples run as a user runs them: a fresh interpreter, a temp folder."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parents[1] / "docs" / "examples"


def run_example(name: str, cwd: Path, *args: str) -> str:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # no warnings, no backend chatter
    return proc.stdout


def is_png(path: Path) -> bool:
    return path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_solve_network_prints_a_gap_to_the_optimum(tmp_path):
    out = run_example("solve_network.py", tmp_path)
    w = {
        m[0]: float(m[1])
        for m in re.findall(r"^(milp-cpsat|de)\s+\w+\s+W_R =\s+([\d.]+)", out, flags=re.M)
    }
    assert set(w) == {"milp-cpsat", "de"}
    assert "milp-cpsat  optimal" in out
    gap = float(re.search(r"gap to the proven optimum: ([\d.]+) %", out).group(1))
    assert gap == pytest.approx(100 * (w["milp-cpsat"] - w["de"]) / w["milp-cpsat"], abs=0.06)
    assert gap >= 0
    # the default output folder is relative to the working directory
    folder = tmp_path / "armpa-examples" / "solve_network"
    assert is_png(folder / "route_milp-cpsat.png") and is_png(folder / "route_de.png")


@pytest.mark.slow
def test_plan_leg_with_de_and_ipopt(tmp_path):
    out = run_example("plan_leg.py", tmp_path, "leg-out")
    rows = re.findall(
        r"^(de|nlp-ipopt)\s+\S+\s+T =\s+([\d.]+) s .* feasible = (\w+)", out, flags=re.M
    )
    assert [r[0] for r in rows] == ["de", "nlp-ipopt"]
    assert all(r[2] == "True" for r in rows)
    distance = float(re.search(r"leg of (\d+) m", out).group(1))
    still_water = float(re.search(r"would take (\d+) s", out).group(1))
    for _, t, _ in rows:
        # no path beats the vehicle's 2.5 m/s plus the 1 m/s peak current all the way,
        # and a good one is not much slower than crossing still water
        assert distance / 3.5 < float(t) < 1.15 * still_water
    assert is_png(tmp_path / "leg-out" / "leg.png")


@pytest.mark.slow
def test_run_mission_writes_fig_7_8_and_table_7_1(tmp_path):
    out = run_example("run_mission.py", tmp_path, "mission-out")
    assert "| Resultant route |" in out
    assert re.search(r"^success: route \d+( -> \d+)+$", out, flags=re.M)
    folder = tmp_path / "mission-out"
    assert is_png(folder / "fig_7_8.png")
    assert (folder / "table_7_1.md").read_text().startswith("| Mission |")


@pytest.mark.slow
def test_gridded_current_plans_in_netcdf_files(tmp_path):
    out = run_example("gridded_current.py", tmp_path, "gc")
    rows = re.findall(r"^(de|nlp-ipopt|hybrid)\s+(\w+)\s+T =\s+([\d.]+) s .* "
                      r"collision-free = (\w+)", out, flags=re.M)
    assert [r[0] for r in rows] == ["de", "nlp-ipopt", "hybrid"]
    assert all(r[1] == "feasible" and r[3] == "True" for r in rows)
    still = float(re.search(r"still water: (\d+) s", out).group(1))
    times = [float(r[2]) for r in rows]
    # the tide runs along the leg (0.4 m/s against 2.5 m/s): faster than still water
    assert all(0.8 * still < t < still for t in times)
    flown = float(re.search(r"s as forecast, ([\d.]+) s flown", out).group(1))
    assert min(times) * (1 - 1e-3) <= flown < still
    folder = tmp_path / "gc"
    for name in ("field.png", "leg.png", "forecast_vs_truth.png"):
        assert is_png(folder / name)
    assert (folder / "truth.nc").read_bytes()[:4] in (b"\x89HDF", b"CDF\x01", b"CDF\x02")


def test_reference_convergence_table_meets_the_closed_forms(tmp_path):
    out = run_example("reference_convergence.py", tmp_path)
    rows = {r.split("|")[1].strip(): [c.strip() for c in r.split("|")[2:-1]]
            for r in out.splitlines() if r.startswith("| ") and "---" not in r}
    times = [float(t) for t in rows["Zermelo shear"][1].split(" / ")]
    limit, exact = float(rows["Zermelo shear"][3]), float(rows["Zermelo shear"][4])
    assert times[0] > times[1] > times[2] > exact * (1 - 1e-4)
    assert abs(limit - exact) < abs(times[2] - exact)
    assert abs(float(rows["uniform current"][3]) / float(rows["uniform current"][4]) - 1) < 1e-3
