"""Mission formulations from TOML (``formulations/mission_ch5.toml``).

A formulation fixes the network generator, the objective, the cost factors
Phi1..Phi5 of (5-5) and per-solver settings; each table becomes the frozen
configuration object it names, so a misspelt key is an error, not a silent
default.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from types import UnionType
from typing import Any, Union, get_args, get_origin, get_type_hints

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.io import read_toml
from armpa_opt.mission.evaluate import CostWeights
from armpa_opt.mission.generate import NetworkConfig
from armpa_opt.mission.problem import OBJECTIVES


@dataclass(frozen=True)
class MissionFormulation:
    """A parsed formulation.

    Attributes:
        objective: ``"book"`` or ``"orienteering"``.
        network: Generator settings.
        phi: Cost factors of (5-5).
        solvers: Per-solver configuration overrides (``get_solver(name, **solvers[name])``).
    """

    objective: str = "book"
    network: NetworkConfig = field(default_factory=NetworkConfig)
    phi: CostWeights = field(default_factory=CostWeights)
    solvers: dict[str, dict[str, Any]] = field(default_factory=dict)

    def solver(self, name: str):
        """The solver ``name`` configured as the formulation says."""
        from armpa_opt.mission.solvers import get_solver

        return get_solver(name, **self.solvers.get(name, {}))


def _describe(hint: Any) -> str:
    """What a value of type ``hint`` looks like in TOML."""
    if hint is bool:
        return "true or false"
    if hint is int:
        return "an integer"
    if hint is float:
        return "a number"
    if hint is str:
        return "a string"
    if get_origin(hint) is tuple:
        item = _describe(get_args(hint)[0]).removeprefix("a ")
        return f"a list of {len(get_args(hint))} {item}s"
    args = [a for a in get_args(hint) if a is not type(None)]
    return " or ".join(_describe(a) for a in args) or str(hint)


def _typed(where: str, value: Any, hint: Any) -> Any:
    """``value`` checked against a dataclass field type (TOML lists become tuples).

    Raises:
        ConfigError: Naming ``where`` and the expected type.
    """
    origin, args = get_origin(hint), get_args(hint)
    if origin in (Union, UnionType):
        if value is None and type(None) in args:
            return None
        for arg in (a for a in args if a is not type(None)):
            try:
                return _typed(where, value, arg)
            except ConfigError:
                continue
    elif hint is bool:
        if isinstance(value, bool):
            return value
    elif hint is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif hint is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
    elif hint is str:
        if isinstance(value, str):
            return value
    elif origin is tuple:
        if isinstance(value, list | tuple) and len(value) == len(args):
            return tuple(_typed(where, v, a) for v, a in zip(value, args, strict=True))
    else:
        return value
    raise ConfigError(where, f"must be {_describe(hint)}, got {value!r}")


def _table(where: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ConfigError(where, f"must be a table ([{where}] ...), got {value!r}")
    return value


def _reprefix(where: str, exc: ConfigError) -> ConfigError:
    """The same error with its field placed under the table ``where``."""
    message = str(exc).removeprefix(f"{exc.field}: ")
    return ConfigError(f"{where}.{exc.field}", message)


def _build(cls: type, table: Any, where: str) -> Any:
    table = _table(where, table)
    hints = get_type_hints(cls)
    known = [f.name for f in fields(cls)]
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}", f"unknown key (known keys: {', '.join(known)})")
    values = {k: _typed(f"{where}.{k}", v, hints[k]) for k, v in table.items()}
    try:
        return cls(**values)
    except ConfigError as exc:
        raise _reprefix(where, exc) from None


def _check_solvers(solvers: Any) -> dict[str, dict[str, Any]]:
    """Every ``[solvers.NAME]`` table names a registered solver and valid settings."""
    from armpa_opt.mission.solvers import REGISTRY

    out = {}
    for name, table in _table("solvers", solvers).items():
        where = f"solvers.{name}"
        cls = REGISTRY.get(name)
        table = _table(where, table)
        try:
            cls(**table)  # validates the names and values now
        except ConfigError as exc:
            raise _reprefix(where, exc) from None
        except TypeError as exc:
            # a value of a type the solver's own checks do not expect (e.g. a table)
            raise ConfigError(where, f"invalid settings ({exc})") from None
        out[name] = dict(table)
    return out


def load_formulation(path: str | Path) -> MissionFormulation:
    """Read a mission formulation TOML.

    Raises:
        InputError: If the file is missing, unreadable, empty or not valid TOML.
        ConfigError: Naming the table and key of an invalid value.
    """
    data = read_toml(path)
    unknown = sorted(set(data) - {"objective", "network", "phi", "solvers"})
    if unknown:
        raise ConfigError(
            unknown[0], "unknown table or key (known: objective, network, phi, solvers)"
        )
    objective = data.get("objective", "book")
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise ConfigError(
            "objective", f"must be one of {', '.join(OBJECTIVES)}, got {objective!r}"
        )
    return MissionFormulation(
        objective=objective,
        network=_build(NetworkConfig, data.get("network", {}), "network"),
        phi=_build(CostWeights, data.get("phi", {}), "phi"),
        solvers=_check_solvers(data.get("solvers", {})),
    )
