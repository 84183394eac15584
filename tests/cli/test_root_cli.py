"""The root command as a new user meets it: version, usage errors, help."""

import importlib.metadata

import pytest

from armpa_opt.cli.testing import run_installed


def test_version_is_the_installed_one():
    p = run_installed("--version")
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == f"armpa_opt {importlib.metadata.version('armpa_opt')}"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["mission", "solve", "--budget", "abc"], "'--budget'"),
        (["mission", "solve", "--no-such-option"], "--no-such-option"),
        (["mission", "solve", "--budget"], "--budget"),
        (["no-such-command"], "no-such-command"),
        (["motion", "solve", "--kinematics", "warp"], "--kinematics"),
        (["run", "--seed", "1.5"], "--seed"),
    ],
)
def test_usage_error_is_one_line_exit_2(args, needle):
    p = run_installed(*args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""


def test_every_group_has_help():
    for group in ("world", "mission", "motion", "study"):
        p = run_installed(group, "--help")
        assert p.returncode == 0 and "Usage" in p.stdout, p.stderr


def test_debug_shows_the_traceback_of_a_user_error():
    p = run_installed("--debug", "mission", "solve", "--budget", "-1")
    assert p.returncode != 0 and "Traceback" in p.stderr and "ConfigError" in p.stderr


def test_the_cli_never_imports_click():
    # typer >= 0.29 carries its own parser; a fresh install need not have click at all
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from armpa_opt.cli.common import run_guarded\n"
        "from armpa_opt.cli.main import app\n"
        "rc = run_guarded(app, ['mission', 'solve', '--budget', 'abc'])\n"
        "assert rc == 2, rc\n"
        "assert 'click' not in sys.modules, 'click was imported'\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr


def test_threads_option_is_checked_and_results_do_not_depend_on_it():
    import json as json_

    bad = run_installed("--threads", "0", "mission", "solvers")
    assert bad.returncode == 2 and "--threads" in bad.stderr
    leg = ("motion", "solve", "--solver", "de", "--scenario", "ch6-s2", "--seed", "3",
           "--set", "pop_size=24", "--set", "iterations=5", "--json")
    outs = [run_installed("--threads", n, *leg) for n in ("1", "2")]
    rows = [json_.loads(o.stdout) for o in outs]
    assert all(o.returncode == 0 for o in outs)
    assert rows[0]["objective"] == rows[1]["objective"]
