"""Checks of single settings: a ConfigError that names the field and what is allowed."""

from __future__ import annotations

import math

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
