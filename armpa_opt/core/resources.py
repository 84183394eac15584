"""Files shipped with the package, found by name from any folder.

The book's parameter sets live in ``formulations/`` (installed with the
package), so ``armpa run --config armpa_ch7`` works wherever the command runs;
a path to a file of one's own is accepted everywhere a name is.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from armpa_opt.core.errors import InputError

_CHECKOUT = {"formulations": "formulations", "study_specs": "studies"}
"""Shipped folder -> its top-level folder in a checkout (pyproject's package-dir)."""


def _folder(name: str) -> Path:
    """The shipped folder ``name``: inside an installed package, else in the checkout.

    A wheel carries ``formulations/`` and ``studies/`` as ``armpa_opt/formulations``
    and ``armpa_opt/study_specs`` (pyproject's ``package-dir`` mapping); a checkout
    (an editable install, or ``PYTHONPATH`` at the repository) has them at the top
    level beside the package.
    """
    installed = Path(str(resources.files("armpa_opt"))) / name
    if installed.is_dir():
        return installed
    return Path(str(resources.files("armpa_opt"))).parent / _CHECKOUT[name]


def list_formulations() -> list[str]:
    """Names of the built-in formulations (``formulations/NAME.toml``)."""
    folder = _folder("formulations")
    return sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []


def formulation_path(name_or_path: str | Path, option: str = "--config") -> Path:
    """The file of a built-in formulation by name, or the given file path.

    Raises:
        InputError: If it is neither an existing file nor a built-in name; the
            message lists the built-in names.
    """
    p = Path(name_or_path)
    if p.is_file():
        return p
    if p.exists():
        raise InputError(f"{option} {p}: is a folder; give a TOML file")
    text = str(name_or_path)
    stem = text[:-5] if text.endswith(".toml") else text
    if "/" not in stem and "\\" not in stem:
        builtin = _folder("formulations") / f"{stem}.toml"
        if builtin.is_file():
            return builtin
    raise InputError(
        f"{option} {text}: file does not exist and is not a built-in formulation "
        f"(built-in: {', '.join(list_formulations())})"
    )


def list_study_specs() -> list[str]:
    """Names of the built-in study specs (``studies/NAME.toml``)."""
    folder = _folder("study_specs")
    return sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []


def builtin_study_spec(name: str) -> Path | None:
    """The shipped study spec called ``name`` (``None`` if there is none)."""
    stem = name[:-5] if name.endswith(".toml") else name
    if "/" in stem or "\\" in stem:
        return None
    path = _folder("study_specs") / f"{stem}.toml"
    return path if path.is_file() else None


@functools.cache
def shipped(name: str) -> Mapping[str, Any]:
    """The parsed table of the shipped formulation ``formulations/<name>.toml`` (cached).

    Treat it as read-only (:func:`armpa_opt.core.config.shipped_table` returns a copy
    to edit). Only the standard library is imported: the layers' own dataclasses read
    their defaults here without loading pydantic.
    """
    from armpa_opt.core.io import read_toml

    return read_toml(formulation_path(name))


def shipped_default(name: str, *keys: str) -> Any:
    """A factory of the value at ``keys`` of a shipped formulation, for a dataclass field.

    ``field(default_factory=shipped_default("mission_ch5", "network", "n_tasks"))``
    makes the file the one place the default is written; a list is read as a tuple.
    """
    def factory() -> Any:
        value: Any = shipped(name)
        for key in keys:
            value = value[key]
        return tuple(value) if isinstance(value, list) else value

    return factory


def installed_script() -> Path:
    """The ``armpa`` console script next to the running interpreter.

    Raises:
        FileNotFoundError: If the package's console script is not installed there.
    """
    script = Path(sys.executable).with_name("armpa")
    if not script.exists():
        raise FileNotFoundError(
            f"the 'armpa' console script is not installed next to {sys.executable}"
        )
    return script
