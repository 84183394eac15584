"""The one configuration loader: TOML → validated, frozen pydantic models.

Every formulation file (``formulations/*.toml``) is read the same way:
:func:`read_model` reads the file with :func:`armpa_opt.core.io.read_toml`
and validates one of its tables against a :class:`StrictModel` (unknown keys
refused, NaN and infinity refused, numbers bounded); any failure becomes one
:class:`~armpa_opt.core.errors.ConfigError` naming the dotted field, e.g.
``loop.time_reserve`` or ``solvers.motion_options.pop_siz``
(:func:`validation_to_config_error`).

The book's defaults are written once, in the shipped formulation files. A
model that declares ``defaults_from = ("armpa_ch7", "loop")`` takes every key
a caller leaves out from that table of the shipped file (:func:`shipped_table`),
so ``SynchronConfig()`` *is* the ``[loop]`` table of ``armpa_ch7.toml``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, ClassVar, TypeVar, get_type_hints

from pydantic import (
    BaseModel,
    ConfigDict,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.io import read_toml
from armpa_opt.core.resources import shipped

__all__ = [
    "FromFormulation",
    "StrictModel",
    "merge_defaults",
    "parse_assignments",
    "read_model",
    "shipped",
    "shipped_table",
    "validate",
    "validation_to_config_error",
]

M = TypeVar("M", bound=BaseModel)


class StrictModel(BaseModel):
    """Base of every config model: frozen, unknown keys refused, no NaN or infinity."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _flags_are_booleans(cls, value: Any, info: ValidationInfo) -> Any:
        # pydantic reads 0/1 and "yes"/"off" as booleans; a TOML file has true and false,
        # and a number in a flag is more often a value written under the wrong key
        field = cls.model_fields.get(info.field_name or "")
        if field is not None and field.annotation is bool and not isinstance(value, bool):
            raise ValueError(f"expected true or false, got {value!r}")
        return value


# ---------------------------------------------------------------- shipped defaults


def shipped_table(name: str, *keys: str) -> dict[str, Any]:
    """A copy of the table ``keys`` (e.g. ``"loop"``) of a shipped formulation.

    Raises:
        ConfigError: If the shipped file lacks that table (a broken installation).
    """
    table: Any = shipped(name)
    for i, key in enumerate(keys):
        table = table.get(key) if isinstance(table, Mapping) else None
        if not isinstance(table, Mapping):
            where = ".".join(keys[: i + 1])
            raise ConfigError(where, f"missing from the shipped formulation {name}.toml")
    return copy.deepcopy(dict(table))


def merge_defaults(defaults: Mapping[str, Any], data: Any) -> Any:
    """``data`` over ``defaults``, table by table (``data`` that is not a table is kept)."""
    if not isinstance(data, Mapping):
        return data
    out = copy.deepcopy(dict(defaults))
    for key, value in data.items():
        base = out.get(key)
        both_tables = isinstance(value, Mapping) and isinstance(base, Mapping)
        out[key] = merge_defaults(base, value) if both_tables else value
    return out


class FromFormulation(StrictModel):
    """A config model whose omitted keys take the values of a shipped formulation.

    Subclasses set ``defaults_from`` to the file name and table path, e.g.
    ``("armpa_ch7", "loop")``; their fields then carry bounds but no defaults
    of their own, so the file is the one place the defaults are declared.
    """

    defaults_from: ClassVar[tuple[str, ...]] = ()

    @model_validator(mode="before")
    @classmethod
    def _fill_from_formulation(cls, data: Any) -> Any:
        if not cls.defaults_from:
            return data
        return merge_defaults(shipped_table(*cls.defaults_from), data)


# ---------------------------------------------------------------- loading


def validate(model: type[M], data: Any, prefix: str = "") -> M:
    """``data`` validated as ``model``.

    Raises:
        ConfigError: Naming the dotted field (under ``prefix``) of the first problem.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise validation_to_config_error(exc, model, prefix) from None


def read_model(path: str | Path, model: type[M], table: str | None = None) -> M:
    """Read a TOML file and validate it (or its ``[table]``, if it has one) as ``model``.

    Raises:
        InputError: If the file is missing, unreadable, empty or not valid TOML.
        ConfigError: Naming the dotted field of an unknown key or a wrong value.
    """
    data: Any = read_toml(path)
    prefix = ""
    if table is not None and isinstance(data.get(table), Mapping):
        data, prefix = data[table], table
    return validate(model, data, prefix)


# ---------------------------------------------------------------- error messages


def _nested(ann: Any) -> Any:
    """The model or dataclass type inside a field annotation (``X | None`` included)."""
    for a in (ann, *getattr(ann, "__args__", ())):
        if isinstance(a, type) and (issubclass(a, BaseModel) or dataclasses.is_dataclass(a)):
            return a
    return None


def _field_info(cls: Any, name: str) -> Any:
    if isinstance(cls, type) and issubclass(cls, BaseModel):
        return cls.model_fields.get(name)
    return None


def _keys_of(cls: Any) -> list[str]:
    if isinstance(cls, type) and issubclass(cls, BaseModel):
        return list(cls.model_fields)
    if dataclasses.is_dataclass(cls):
        return [f.name for f in dataclasses.fields(cls)]
    return []


def _owner(model: type[BaseModel], loc: tuple[Any, ...]) -> Any:
    """The model (or dataclass) that holds the last part of ``loc``."""
    cls: Any = model
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        if dataclasses.is_dataclass(cls):
            cls = _nested(get_type_hints(cls).get(str(part)))
        else:
            info = _field_info(cls, str(part))
            cls = _nested(info.annotation) if info is not None else None
        if cls is None:
            return None
    return cls


def _field_range(model: type[BaseModel], loc: tuple[Any, ...]) -> str:
    """Human-readable bounds of the field at ``loc`` (empty if unknown)."""
    names = [p for p in loc if not isinstance(p, int)]
    if not names:
        return ""
    info = _field_info(_owner(model, tuple(names)), str(names[-1]))
    if info is None:
        return ""
    lo = hi = None
    lo_op = hi_op = ""
    for m in info.metadata:
        if getattr(m, "gt", None) is not None:
            lo, lo_op = m.gt, "<"
        if getattr(m, "ge", None) is not None:
            lo, lo_op = m.ge, "<="
        if getattr(m, "lt", None) is not None:
            hi, hi_op = m.lt, "<"
        if getattr(m, "le", None) is not None:
            hi, hi_op = m.le, "<="
    if lo is None and hi is None:
        return ""
    left = f"{lo:g} {lo_op} " if lo is not None else ""
    right = f" {hi_op} {hi:g}" if hi is not None else ""
    return f"allowed {left}value{right}"


def _known_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> str:
    """Comma-separated keys of the model holding ``loc``'s last part."""
    return ", ".join(_keys_of(_owner(model, loc)))


def validation_to_config_error(exc: ValidationError, model: type[BaseModel],
                               prefix: str = "") -> ConfigError:
    """Turn a pydantic error into a :class:`ConfigError` naming fields and ranges.

    A :class:`ConfigError` raised inside validation (by a runtime dataclass's own
    checks, or a solver refusing a setting) keeps its field, placed under the
    path where it arose.

    Args:
        exc: The validation error.
        model: The model that was validated (to look up bounds and known keys).
        prefix: Dotted path prepended to every field (e.g. ``"world"``).
    """
    parts = []
    first = ""
    for e in exc.errors():
        loc = tuple(e["loc"])
        inner = (e.get("ctx") or {}).get("error")
        path = ((prefix,) if prefix else ()) + loc
        msg = e["msg"].removeprefix("Value error, ")
        if isinstance(inner, ConfigError):
            path += (inner.field,)
            msg = str(inner).removeprefix(f"{inner.field}: ")
        elif e["type"] in ("extra_forbidden", "unexpected_keyword_argument"):
            keys = _known_keys(model, loc)
            msg = "unknown key" + (f" (known keys: {keys})" if keys else "")
        else:
            rng = _field_range(model, loc)
            if rng:
                msg = f"{msg} ({rng}, got {e.get('input')!r})"
        name = ".".join(str(p) for p in path) or "(root)"
        first = first or name
        parts.append(f"{name}: {msg}" if name != first or len(parts) else msg)
    return ConfigError(first, "; ".join(parts))


def parse_assignments(items: Iterable[str], field: str) -> dict[str, Any]:
    """``["a=1", "b.c=true"]`` → ``{"a": 1, "b": {"c": True}}``; values are TOML.

    The one reader of ``KEY=VALUE`` settings: the command line's ``--set`` and a
    study's ``loop`` factor (``'key=value; key=value'``). A value that is not a
    TOML literal is taken as a bare string, so ``backend=HIGHS`` works as well as
    ``backend='"HIGHS"'``.

    Raises:
        ConfigError: Under ``field`` for a malformed item, under the key for a
            value that is not finite.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(field, f"expected KEY=VALUE, got {item!r}")
        parts = key.split(".")
        if any(not p.strip() for p in parts):
            raise ConfigError(field, f"malformed key {key!r} in {item!r}")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except (ValueError, RecursionError):  # not a TOML literal (or one past tomllib's limits)
            value = text.strip()
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(key, f"must be a finite number, got {text.strip()!r}")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p.strip(), {})
            if not isinstance(node, dict):
                raise ConfigError(field, f"{key!r} conflicts with an earlier setting")
        node[parts[-1].strip()] = value
    return out
