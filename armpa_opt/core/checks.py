"""Checks of single settings: a ConfigError that names the field and what is allowed.

Every configuration dataclass (solver, engine, network, weights, sensors) checks
its values with these; the pydantic models of the files check theirs with
pydantic's constraints and :mod:`armpa_opt.core.config`'s strict types.
"""

from __future__ import annotations

import math
import numbers

from armpa_opt.core.errors import ConfigError


def check_number(value: object, field: str, *, minimum: float = 0.0, strict: bool = False,
                 unit: str = "") -> None:
    """Raise unless ``value`` is a finite number ``>= minimum`` (``> minimum`` if ``strict``).

    Args:
        value: The setting's value.
        field: The name the error gives (the user's spelling of the setting).
        minimum: The lowest allowed value.
        strict: Refuse ``minimum`` itself.
        unit: Unit shown after the bound in the message (e.g. ``"m"``, ``"m/s"``).
    """
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or (value <= minimum if strict else value < minimum):
        bound = f"{'>' if strict else '>='} {minimum:g}" + (f" {unit}" if unit else "")
        raise ConfigError(field, f"must be {bound}, got {value!r}")


def check_choice(cfg: object, name: str, choices: tuple[str, ...]) -> None:
    """Raise unless the setting ``cfg.name`` is one of ``choices``."""
    value = getattr(cfg, name)
    if value not in choices:
        raise ConfigError(name, f"must be one of {', '.join(choices)}, got {value!r}")


def check_int(cfg: object, name: str, minimum: int) -> None:
    """Raise unless the setting ``cfg.name`` is an integer >= ``minimum``."""
    value = getattr(cfg, name)
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < minimum:
        raise ConfigError(name, f"must be an integer >= {minimum}, got {value!r}")


def check_range(cfg: object, name: str, lo: float, hi: float) -> None:
    """Raise unless the setting ``cfg.name`` is a finite number with ``lo <= value <= hi``."""
    value = getattr(cfg, name)
    if not (isinstance(value, int | float) and math.isfinite(value) and lo <= value <= hi):
        raise ConfigError(name, f"must lie in [{lo}, {hi}], got {value!r}")
