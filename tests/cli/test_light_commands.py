"""Help and listings import nothing heavy: the registries' names come from the catalogue.

A structural check (which modules a command loads), not a wall-clock one: the
time these commands take is measured by the perf study, from the shell.
"""

import json
import subprocess
import sys

import pytest

HEAVY = ("numpy", "numba", "scipy", "casadi", "ortools", "pyscipopt", "pymoo", "cvxpy",
         "matplotlib", "xarray", "armpa_opt.mission.solvers", "armpa_opt.motion.solvers",
         "armpa_opt.world")

PROBE = """
import json, sys
sys.argv = ["armpa", *{args!r}]
from armpa_opt.cli.main import main
try:
    main()
except SystemExit as exc:
    code = exc.code
sys.stderr.write("\\nPROBE" + json.dumps([code, sorted(m for m in {heavy!r} if m in sys.modules)]))
"""


@pytest.mark.parametrize("args", [["--help"], ["mission", "solvers", "--json"],
                                  ["motion", "solvers"], ["mission", "solve", "--help"],
                                  ["motion", "solve", "--help"], ["run", "--help"],
                                  ["study", "--help"], ["world", "--help"]])
def test_a_command_that_only_prints_loads_no_numerical_library(args):
    out = subprocess.run([sys.executable, "-c", PROBE.format(args=args, heavy=HEAVY)],
                         capture_output=True, text=True, check=True)
    code, loaded = json.loads(out.stderr.rsplit("PROBE", 1)[1])
    assert code in (0, None) and loaded == []


def test_the_listing_is_the_registry():
    out = subprocess.run([sys.executable, "-m", "armpa_opt.cli.main", "mission", "solvers",
                          "--json"], capture_output=True, text=True, check=True)
    from armpa_opt._catalog import describe
    from armpa_opt.mission.solvers import REGISTRY

    listed = json.loads(out.stdout)
    assert sorted(listed) == sorted(REGISTRY)
    for name, row in listed.items():
        live = describe(REGISTRY.get(name))
        assert row == {k: live[k] for k in row}
