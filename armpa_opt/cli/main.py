"""Entry point of the ``armpa`` command.

Sub-command groups live in sibling modules and are added here. Usage errors
are typer's (exit 2); every error a user causes through values, files or
settings is one ``error: ...`` line on stderr with exit code 2.
"""

from __future__ import annotations

import gc
import sys
from typing import Annotated

import typer

from armpa_opt.cli import mission, motion, study, world
from armpa_opt.cli.common import STATE, command_group, configure_logging, run_guarded
from armpa_opt.cli.run import run
from armpa_opt.core.errors import ConfigError

app = command_group(
    "ARMPA mission-motion planning for autonomous underwater vehicles.",
    name="armpa",
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.add_typer(world.app, name="world")
app.add_typer(mission.app, name="mission")
app.add_typer(motion.app, name="motion")
app.add_typer(study.app, name="study")
app.add_typer(study.docs_app, name="docs")
app.command("run")(run)


def _version(value: bool) -> None:
    if value:
        from armpa_opt.core.version import __version__

        typer.echo(f"armpa_opt {__version__}")
        raise typer.Exit(0)


@app.callback()
def root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True,
                     help="Print the package version and exit."),
    ] = False,
    verbose: Annotated[
        int,
        typer.Option("--verbose", "-v", count=True,
                     help="Show log messages, the solver backends' included (debug level)."),
    ] = 0,
    debug: Annotated[
        bool, typer.Option("--debug", help="Show the traceback of an error.")
    ] = False,
    threads: Annotated[
        int | None,
        typer.Option("--threads", help="Threads that cost a population's paths side by side "
                     "(default: every core; the same results on any number)."),
    ] = None,
) -> None:
    """ARMPA mission-motion planning for autonomous underwater vehicles."""
    import os

    from armpa_opt.core.threads import available_cores, set_compute_threads, single_threaded_blas

    # the command line only ever writes image files: main() sets MPLBACKEND for the
    # process; run inside a Python session that already loaded matplotlib, switch it
    if "matplotlib" in sys.modules:
        sys.modules["matplotlib"].use("Agg")
    if threads is not None:
        if threads < 1:
            raise ConfigError("--threads", f"must be an integer >= 1, got {threads}")
        set_compute_threads(threads)
    elif not os.environ.get("ARMPA_THREADS"):  # else the variable's count
        set_compute_threads(available_cores())
    single_threaded_blas()  # small arrays: BLAS threads would only spin
    STATE.debug = debug
    STATE.verbose = verbose
    configure_logging(verbose)


def main() -> None:
    """Run the CLI, turning user errors into one message and a non-zero exit."""
    import os

    os.environ["MPLBACKEND"] = "Agg"  # read when matplotlib is imported (it is not yet)
    code = run_guarded(app)
    # the process ends here: the collector's last passes over everything still alive
    # (the compiled kernels' objects among them) would cost about 0.3 s and free nothing
    # the operating system does not reclaim; files were closed where they were written
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":
    main()
