"""A current written as one line of text: the ``--current`` option and :func:`prepare_leg`.

The command line's ``motion solve``, ``world info``/``show`` and ``run`` and the
public API read the same text. A value is an analytic field, ``none``,
``uniform:u=..,v=..[,w=..]``, ``shear:k=..`` or
``vortices:seed=..,count=..,speed=..``, or an ocean-model dataset, ``PATH`` or
``PATH:u=NAME,v=NAME,depth=NAME,...,extrapolate=hold,start=ISO-DATETIME``. A
path is recognised as an existing file or by its suffix (``.nc``, ``.nc4``,
``.cdf``). Every value becomes the ``[current]`` table of a formulation
(:class:`~armpa_opt.world.config.CurrentConfig`) and is validated by it, so the
option and the TOML key accept the same fields within the same bounds, and a
bad value is one error naming ``--current``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from armpa_opt.core.config import validate
from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.world.config import DATASET_NAMES, CurrentConfig

DATASET_SUFFIXES = (".nc", ".nc4", ".cdf")
"""File suffixes read as a NetCDF current even before the file is looked at."""

ANALYTIC = {
    "none": {},
    "uniform": {"u": "u", "v": "v", "w": "w"},
    "shear": {"k": "k"},
    "vortices": {"seed": "seed", "count": "count", "speed": "speed_max"},
}
"""Analytic kinds and their parameters: option name → ``[current]`` key."""

DATASET_OPTIONS = (*DATASET_NAMES, "extrapolate", "start", "time_varying")
"""Options after a dataset path: variable/coordinate names, ``extrapolate``, ``start``."""



def _is_dataset(text: str) -> bool:
    return text.lower().endswith(DATASET_SUFFIXES) or Path(text).expanduser().is_file()


def split_dataset(text: str) -> tuple[str, str] | None:
    """``(path, options)`` of a dataset value, or None if ``text`` names no dataset.

    The path ends at the first ``:`` after which the text before is a dataset
    path, so a path and an option value (``start=2024-03-01T06:00``) may both hold
    colons.
    """
    t = text.strip()
    if _is_dataset(t):
        return t, ""
    for m in re.finditer(":", t):
        head = t[: m.start()]
        if head and _is_dataset(head):
            return head, t[m.end():]
    return None


def dataset_path(path: str, option: str) -> str:
    """The absolute path of an existing dataset file, or one error naming it."""
    p = Path(path).expanduser()
    if not p.exists():
        raise InputError(f"{option} {path}: file does not exist")
    if not p.is_file():
        raise InputError(f"{option} {path}: is a folder; give a NetCDF file")
    return str(p.resolve())


def _pairs(text: str, whole: str, option: str) -> list[tuple[str, str]]:
    out = []
    for item in text.split(","):
        m = re.fullmatch(r"\s*([a-z_]+)\s*=\s*(\S+)\s*", item)
        if not m:
            raise ConfigError(option, f"malformed parameter {item!r} in {whole!r} "
                              "(expected NAME=VALUE)")
        out.append((m.group(1), m.group(2)))
    return out


def _number(key: str, value: str, whole: str, option: str) -> float | int:
    try:
        x = float(value)
    except ValueError:
        raise ConfigError(option, f"not a number in {key}={value} ({whole!r})") from None
    if not math.isfinite(x):
        raise ConfigError(option, f"{key} must be finite, got {value}")
    return int(x) if key in ("seed", "count") and x == int(x) else x


def current_table(text: str, option: str = "--current", *,
                  vortex_seed: int | None = None) -> dict[str, Any]:
    """The ``[current]`` table a ``--current`` value describes (not yet validated).

    Args:
        text: The option's value.
        option: The option's name, for errors.
        vortex_seed: Seed of a vortex field given without ``seed=`` (None: the
            world's derived seed).

    Raises:
        ConfigError: For an unknown kind or parameter, or a malformed value.
        InputError: If a dataset file does not exist.
    """
    kind, _, rest = text.strip().partition(":")
    if kind in ANALYTIC:
        names = ANALYTIC[kind]
        table: dict[str, Any] = {"kind": kind}
        for key, value in (_pairs(rest, text, option) if rest else []):
            if key not in names:
                raise ConfigError(option, f"{kind} takes {sorted(names) or 'no '}"
                                  f"parameters, got {key!r}")
            table[names[key]] = _number(key, value, text, option)
        if kind == "shear" and "k" not in table:
            raise ConfigError(option, "shear needs k, e.g. shear:k=0.002")
        if kind == "vortices" and "seed" not in table and vortex_seed is not None:
            table["seed"] = vortex_seed
        return table
    found = split_dataset(text)
    if found is None:
        raise ConfigError(option, f"kind must be one of {', '.join(ANALYTIC)} or a NetCDF "
                          f"file ({', '.join(DATASET_SUFFIXES)}), got {kind!r}")
    path, rest = found
    table = {"kind": "netcdf", "path": dataset_path(path, option)}
    variables: dict[str, str] = {}
    for key, value in (_pairs(rest, text, option) if rest else []):
        if key in DATASET_NAMES:
            variables[key] = value
        elif key == "extrapolate":
            table["extrapolate"] = value
        elif key == "start":
            table["start_time"] = value
        elif key == "time_varying":
            table["time_varying"] = value
        else:
            raise ConfigError(option, f"unknown option {key!r} after {path} (known: "
                              f"{', '.join(DATASET_OPTIONS)})")
    if variables:
        table["variables"] = variables
    return table


def current_config(text: str, option: str = "--current", *,
                   vortex_seed: int | None = None) -> CurrentConfig:
    """A ``--current`` value as a validated :class:`CurrentConfig` (errors name ``option``).

    Raises:
        ConfigError: For a bad value, e.g. ``--current: k: ... got 1e+308``.
        InputError: If a dataset file does not exist.
    """
    table = current_table(text, option, vortex_seed=vortex_seed)
    try:
        return validate(CurrentConfig, table)
    except ConfigError as exc:
        message = str(exc)
        if table["kind"] == "vortices":  # the option's name of the key
            message = message.replace("speed_max", "speed")
        elif table["kind"] == "netcdf":
            message = message.replace("start_time", "start")
        raise ConfigError(option, message) from None


def with_forecast(cc: CurrentConfig, text: str, option: str = "--forecast-current"
                  ) -> CurrentConfig:
    """``cc`` (a NetCDF current) with the forecast dataset ``text`` (a path only).

    Raises:
        ConfigError: If ``cc`` is not a dataset, or ``text`` is not a dataset path.
        InputError: If the file does not exist.
    """
    if cc.kind != "netcdf":
        raise ConfigError(option, f"needs a NetCDF current to be the truth (--current "
                          f"FILE.nc, or [world.current] kind = 'netcdf'); the current is "
                          f"{cc.kind!r}")
    found = split_dataset(text)
    if found is None:
        raise ConfigError(option, f"expected a NetCDF file ({', '.join(DATASET_SUFFIXES)}), "
                          f"got {text!r}")
    path, rest = found
    if rest:
        raise ConfigError(option, f"takes a file only ({text!r}): the forecast is read with "
                          "the variable names of --current")
    data = cc.model_dump(exclude_unset=True)
    data.update(kind="netcdf", forecast=dataset_path(path, option))
    return validate(CurrentConfig, data)


@contextmanager
def named_by_options(current: str | None, forecast: str | None = None) -> Iterator[None]:
    """Errors of the ``[current]`` settings the options gave, named by the options.

    A world built from ``--current`` reports a bad setting as ``current.KEY`` (the
    table it became); the user wrote ``--current``, so that is what the error names.
    """
    try:
        yield
    except ConfigError as exc:
        head, _, key = exc.field.partition(".")
        given = forecast if key == "forecast" else current
        if head != "current" or not key or given is None:
            raise
        message = str(exc).removeprefix(f"{exc.field}: ")
        if key == "forecast":
            raise ConfigError("--forecast-current", message) from None
        raise ConfigError("--current", f"{key}: {message}") from None
