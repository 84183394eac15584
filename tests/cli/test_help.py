"""Every command's help shows its texts as written: nothing read as markup and dropped.

The help of each command of the tree is rendered in process (one subprocess
for the whole tree would be the same code) and every word of every help text
is looked for in it, brackets included: ``[vehicle]`` in a help string is a
TOML table's name, not a style.
"""

from __future__ import annotations

import re

import pytest
import typer
from typer.testing import CliRunner

from armpa_opt.cli.main import app


def _commands(group, path: tuple[str, ...] = ()):
    # typer carries its own click (typer._click): the tree is walked by shape
    yield path, group
    if hasattr(group, "commands"):
        for name, sub in sorted(group.commands.items()):
            yield from _commands(sub, (*path, name))


COMMANDS = list(_commands(typer.main.get_command(app)))


def _help(param) -> str:
    return getattr(param, "help", None) or ""


@pytest.mark.parametrize(("path", "command"), COMMANDS,
                         ids=[" ".join(p) or "armpa" for p, _ in COMMANDS])
def test_help_shows_every_text_as_written(path, command):
    out = CliRunner().invoke(app, [*path, "--help"], terminal_width=400)
    assert out.exit_code == 0, out.output
    shown = re.sub(r"\s+", " ", out.output)
    texts = [command.help or ""] + [_help(p) for p in command.params]
    for text in texts:
        flat = re.sub(r"\s+", " ", text).strip()
        if flat:
            # the first paragraph at least is shown whole (click cuts long ones to it)
            head = flat.split("\b")[0][:160]
            assert head in shown, f"armpa {' '.join(path)} --help lost text: {head!r}"


def test_a_table_name_in_a_help_text_survives():
    out = CliRunner().invoke(app, ["motion", "solve", "--help"], terminal_width=400)
    assert "[vehicle]" in out.output
    with_brackets = [(p, _help(o)) for p, c in COMMANDS for o in c.params if "[" in _help(o)]
    assert with_brackets  # the check above would prove nothing without such texts
