"""Helpers shared by the CLI sub-commands."""

from __future__ import annotations

import json
import sys
from typing import Any

import typer
from pydantic import ValidationError
from rich.console import Console

from armpa_opt.core.errors import ArmpaError

err_console = Console(stderr=True)


def format_validation_error(exc: ValidationError) -> str:
    """One line per wrong field: ``field.path: message``."""
    parts = []
    for e in exc.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "(root)"
        parts.append(f"{loc}: {e['msg']}")
    return "; ".join(parts)


def run_guarded(app: typer.Typer) -> int:
    """Invoke ``app``; known errors print ``error: ...`` and return 2."""
    try:
        code = app(standalone_mode=False)
    except (ArmpaError, FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        err_console.print(f"[bold red]error:[/] {exc}", highlight=False, soft_wrap=True)
        return 2
    except ValidationError as exc:
        err_console.print(
            f"[bold red]error:[/] {format_validation_error(exc)}", highlight=False, soft_wrap=True
        )
        return 2
    except typer.Exit as exc:
        return exc.exit_code
    except typer.Abort:
        err_console.print("aborted")
        return 1
    except Exception as exc:  # click usage errors arrive as ClickException
        import click

        if isinstance(exc, click.exceptions.ClickException):
            exc.show()
            return exc.exit_code
        raise
    # with standalone_mode off, click returns the code of a typer.Exit instead of raising
    return code if isinstance(code, int) else 0


def print_json(obj: Any) -> None:
    """Print one JSON object on stdout (NaN/inf become null)."""
    sys.stdout.write(json.dumps(_clean(obj), indent=None, default=_default) + "\n")


def _clean(obj: Any) -> Any:
    import math

    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    return obj


def _default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return _clean(float(obj))
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if hasattr(obj, "value"):
        return obj.value
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
