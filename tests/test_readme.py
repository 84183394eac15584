"""Every command shown in README.md runs as written, from an empty folder.

The quick start's set-up steps (``pip install``, ``pytest``) are what this
suite itself runs under; every ``armpa`` command and the Python snippet are
executed with the installed package, outputs landing in a temporary folder.
"""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from armpa_opt.cli.testing import run_installed

README = Path(__file__).parents[1] / "README.md"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README.read_text(encoding="utf-8"), re.S)


def readme_commands() -> list[str]:
    """The ``armpa`` commands of the bash blocks, continuation lines joined."""
    commands = []
    for block in _blocks("bash"):
        text = block.replace("\\\n", " ")
        for line in text.splitlines():
            line = line.split("#", 1)[0].strip()
            for part in (p.strip() for p in line.split("&&")):
                if part.startswith("armpa"):
                    commands.append(" ".join(part.split()))
                elif part and not part.startswith(("pip install", "pytest")):
                    raise AssertionError(f"README shows a command this test cannot run: {part}")
    return commands


COMMANDS = readme_commands()


def test_readme_shows_the_main_job_and_the_tour():
    assert "armpa run" in COMMANDS  # the quick start's main job
    assert len(COMMANDS) >= 10


@pytest.fixture(scope="module")
def user_folder(tmp_path_factory):
    """One folder for all the commands, run in the README's order as a user would."""
    return tmp_path_factory.mktemp("readme")


# whole missions are long: they run with the slow tests
CASES = [pytest.param(c, id=c[:60], marks=[pytest.mark.slow] if c.startswith("armpa run") else [])
         for c in COMMANDS]


@pytest.mark.parametrize("command", CASES)
def test_readme_command_runs(command, user_folder):
    tmp_path = user_folder
    args = shlex.split(command)[1:]
    proc = run_installed(*args, cwd=tmp_path, timeout=1200)
    assert proc.returncode == 0, f"{command}\n{proc.stderr[-2000:]}"
    assert "Traceback" not in proc.stderr
    if "--json" in args:
        import json

        json.loads(proc.stdout)
    if args[0] == "run":
        out = tmp_path / (args[args.index("--out") + 1] if "--out" in args else "armpa-out")
        assert (out / "mission.json").stat().st_size > 0
        assert "Resultant route" in (out / "table_7_1.md").read_text()
    for flag in ("--out", "--plot"):
        if flag in args and args[0] != "run":
            assert (tmp_path / args[args.index(flag) + 1]).stat().st_size > 100


@pytest.mark.parametrize("snippet", _blocks("python"))
def test_readme_python_snippet_runs(snippet, tmp_path):
    proc = subprocess.run([sys.executable, "-c", snippet], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip()


def test_ci_runs_the_readme_test_command():
    lines = [ln.strip() for b in _blocks("bash") for ln in b.splitlines()]
    test_cmd = next(ln for ln in lines if ln.startswith("pip install") and "pytest" in ln)
    ci = (README.parent / ".ci" / "run").read_text(encoding="utf-8")
    assert test_cmd in ci.splitlines()
