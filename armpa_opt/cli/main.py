"""Entry point of the ``armpa`` command.

Sub-command groups live in sibling modules and are added here; every error a
user can cause is reported as one line on stderr with exit code 2.
"""

from __future__ import annotations

import sys

import typer

from armpa_opt.cli import mission, motion, world
from armpa_opt.cli.common import run_guarded
from armpa_opt.cli.run import run

app = typer.Typer(
    name="armpa",
    help="ARMPA mission-motion planning for autonomous underwater vehicles.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.add_typer(world.app, name="world")
app.add_typer(mission.app, name="mission")
app.add_typer(motion.app, name="motion")
app.command("run")(run)


def main() -> None:
    """Run the CLI, turning user errors into one message and a non-zero exit."""
    sys.exit(run_guarded(app))


if __name__ == "__main__":
    main()
