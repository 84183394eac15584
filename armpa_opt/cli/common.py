"""Helpers shared by the CLI sub-commands: error policy, settings, JSON, enumerations."""

from __future__ import annotations

import enum
import logging
import math
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console

from armpa_opt.core.errors import ArmpaError, ConfigError, InputError

if TYPE_CHECKING:  # pydantic is loaded by the commands that read configuration
    from pydantic import ValidationError

err_console = Console(stderr=True)


class CLIState:
    """Options of the root command that every sub-command sees."""

    debug: bool = False
    verbose: int = 0


STATE = CLIState()


CURRENT_HELP = (
    "none | uniform:u=..,v=..[,w=..] | shear:k=.. | vortices:seed=..,count=..,speed=.. | "
    "FILE.nc[:u=NAME,v=NAME,depth=NAME,time=NAME,lon=NAME,lat=NAME,extrapolate=hold,"
    "start=ISO-TIME,time_varying=true|false] (an ocean-model dataset)."
)
"""What ``--current`` accepts (read by :mod:`armpa_opt.world.current_text`)."""


def command_group(help: str, **kwargs: Any) -> typer.Typer:
    """A ``typer.Typer`` group as every ``armpa`` group is made.

    Help texts are plain text (``rich_markup_mode=None``): a ``[vehicle]`` in
    them is a TOML table's name, not markup for rich to swallow. A group
    without a command shows its help.
    """
    kwargs.setdefault("no_args_is_help", True)
    return typer.Typer(help=help, rich_markup_mode=None, **kwargs)


def _is_validation_error(exc: BaseException) -> bool:
    """A pydantic ValidationError (pydantic is only loaded if a command read a config)."""
    pydantic = sys.modules.get("pydantic")
    return pydantic is not None and isinstance(exc, pydantic.ValidationError)


def _is_user_error(exc: BaseException) -> bool:
    """An error a user causes through values, files or settings (one line, exit 2)."""
    return isinstance(exc, ArmpaError | OSError) or _is_validation_error(exc)


def format_validation_error(exc: ValidationError) -> str:
    """One line per wrong field: ``field.path: message``."""
    parts = []
    for e in exc.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "(root)"
        parts.append(f"{loc}: {e['msg']}")
    return "; ".join(parts)


def _os_error_text(exc: OSError) -> str:
    name = exc.filename if exc.filename is not None else ""
    if isinstance(exc, FileNotFoundError):
        return f"{name}: file does not exist" if name else "file does not exist"
    if isinstance(exc, IsADirectoryError):
        return f"{name}: is a folder; give a file name"
    if isinstance(exc, PermissionError):
        return f"{name}: permission denied"
    reason = exc.strerror or str(exc)
    return f"{name}: {reason}" if name else reason


def error(message: str) -> None:
    """Print ``error: message`` on stderr as one line."""
    from rich.markup import escape

    # the message is text, not markup: a "[current]" in it must be printed as written
    err_console.print(f"[bold red]error:[/] {escape(message)}", highlight=False,
                      soft_wrap=True, markup=True)


def _usage_text(exc: typer.TyperException) -> str:
    """One line for a usage error: the command, typer's message and where help is."""
    message = " ".join(exc.format_message().split()).replace("Value error, ", "")
    ctx = getattr(exc, "ctx", None)
    if ctx is None:
        return message
    return f"{ctx.command_path}: {message} (see '{ctx.command_path} --help')"


def run_guarded(app: typer.Typer, args: list[str] | None = None) -> int:
    """Invoke ``app`` and return the exit status.

    Usage errors (unknown option or command, wrong type, missing value) and
    errors a user causes through values, files or settings print one
    ``error: ...`` line on stderr and give 2; with ``--debug`` the latter show
    their traceback. Anything else is a bug and keeps its traceback.
    """
    try:
        code = app(args=args, standalone_mode=False)
    except typer.TyperException as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":
            # a group called without a command: its help text, as typer would show it
            typer.echo(exc.format_message(), err=True)
            return 2
        error(_usage_text(exc))
        return exc.exit_code if exc.exit_code else 2
    except typer.Exit as exc:
        return exc.exit_code
    except typer.Abort:
        error("aborted")
        return 1
    except Exception as exc:
        if not _is_user_error(exc) or STATE.debug:
            raise
        if _is_validation_error(exc):
            error(format_validation_error(exc))
        elif isinstance(exc, OSError) and not isinstance(exc, ArmpaError):
            error(_os_error_text(exc))
        else:
            error(str(exc))
        return 2
    except KeyboardInterrupt:
        error("interrupted")
        return 130
    # with standalone mode off, the code of a typer.Exit is returned instead of raised
    return code if isinstance(code, int) else 0


class _StderrHandler(logging.StreamHandler):
    """A stream handler writing to whatever ``sys.stderr`` is when a record is emitted.

    A handler that kept the stream it was made with would write to a closed stream
    once a caller that captured stderr (a test runner, ``typer.testing.CliRunner``,
    a notebook) has let it go.
    """

    @property  # type: ignore[override]
    def stream(self):  # noqa: D102
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:
        pass


def configure_logging(verbose: int) -> None:
    """Route library and backend log records to stderr (``-v``: debug level)."""
    level = logging.DEBUG if verbose > 0 else logging.WARNING
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger("armpa_opt")
    root.handlers[:] = [handler]
    root.setLevel(level)
    root.propagate = False


def choice_enum(name: str, values: Iterable[str]) -> type[enum.Enum]:
    """A string enumeration whose members are ``values`` (typer shows them in --help)."""
    return enum.Enum(name, {v: v for v in values}, type=str)  # type: ignore[return-value]


def value_of(choice: Any) -> Any:
    """The plain value of an enumeration member (or the argument itself)."""
    return choice.value if isinstance(choice, enum.Enum) else choice


# ---------------------------------------------------------------- options of several commands

JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")]
SolverSeedOpt = Annotated[
    int, typer.Option("--seed", help="Seed of the solver's random choices.")
]
TimeLimitOpt = Annotated[
    float | None, typer.Option("--time-limit", help="Wall-clock limit in s.")
]
ThreeDOpt = Annotated[bool, typer.Option("--3d", help="Add a 3-D view to the figure.")]


def option_names(*arguments: str) -> dict[str, str]:
    """The options of API arguments, for an API function's ``names`` (``a_b`` → ``--a-b``)."""
    return {a: "--" + a.replace("_", "-") for a in arguments}


def check_seconds(value: float | None, option: str) -> None:
    """Refuse a duration (``--time-limit``, ``--budget``) that is not a finite number > 0."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise ConfigError(option, f"must be a finite number of seconds > 0, got {value}")


# ---------------------------------------------------------------- settings


def read_settings_file(path: Path, option: str = "--config") -> dict[str, Any]:
    """A TOML file of settings, read with clear errors (:func:`.core.io.read_toml`)."""
    from armpa_opt.core.io import read_toml

    try:
        return read_toml(path)
    except InputError as exc:
        raise InputError(f"{option} {exc}") from None


def merge_settings(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    """Recursive merge; ``extra`` wins."""
    out = dict(base)
    for k, v in extra.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge_settings(out[k], v)
        else:
            out[k] = v
    return out


def solver_settings(config: Path | None, sets: list[str] | None) -> dict[str, Any]:
    """Settings from ``--config FILE`` then ``--set KEY=VALUE`` (later wins)."""
    data = read_settings_file(config) if config is not None else {}
    from armpa_opt.core.config import parse_assignments

    return merge_settings(data, parse_assignments(sets or [], "--set"))


def make_solver(cls: type, settings: dict[str, Any]) -> Any:
    """Instantiate a solver with flat settings; errors name the setting."""
    nested = sorted(k for k, v in settings.items() if isinstance(v, dict))
    if nested:
        raise ConfigError(
            nested[0], f"is not a setting of solver {cls.name!r} (a table is not allowed here)"
        )
    return cls(**settings)  # the solver names a bad setting itself


def _writable_folder(folder: Path, out: Path, option: str) -> None:
    """Create ``folder`` (for ``out``) and check it can be written; one message if not."""
    import os

    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise InputError(f"{option} {out}: {folder} or a parent of it is not a folder") \
            from None
    except PermissionError:
        raise InputError(f"{option} {out}: cannot create folder {folder} (permission denied)") \
            from None
    if not os.access(folder, os.W_OK):
        raise InputError(f"{option} {out}: folder {folder} is not writable")


def check_out_path(out: Path, option: str = "--out") -> Path:
    """Create ``out``'s folder; refuse a folder or an unwritable place with one message."""
    if out.exists() and out.is_dir():
        raise InputError(f"{option} {out}: is a folder; give a file name")
    _writable_folder(out.parent, out, option)
    return out


def check_out_dir(out: Path, option: str = "--out") -> Path:
    """Create the output folder ``out``; refuse a file or an unwritable place."""
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} {out}: is a file; give a folder")
    _writable_folder(out, out, option)
    return out


# ---------------------------------------------------------------- output


def print_json(obj: Any) -> None:
    """Print one JSON object on stdout (NaN/inf become null)."""
    from armpa_opt.core.jsonio import dumps

    sys.stdout.write(dumps(obj) + "\n")


def is_terminal() -> bool:
    """Whether stdout is an interactive terminal (for live progress displays)."""
    return sys.stdout.isatty()


def solver_table(layer: str, as_json: bool) -> None:
    """Print a layer's solvers with their capabilities (or one JSON object).

    Read from :mod:`armpa_opt.core.catalog`: listing imports no solver.
    """
    from armpa_opt.core.catalog import catalog

    keys = ("layer", "exact", "stochastic", "objectives", "requires", "doc")
    entries = catalog(layer)
    rows = {name: {k: entries[name][k] for k in keys} for name in sorted(entries)}
    if as_json:
        print_json(rows)
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{layer} solvers")
    for col in ("name", "kind", "objectives", "description"):
        table.add_column(col)
    for name, r in rows.items():
        kind = "exact" if r["exact"] else ("stochastic" if r["stochastic"] else "deterministic")
        table.add_row(name, kind, ", ".join(r["objectives"]), r["doc"])
    Console().print(table)
