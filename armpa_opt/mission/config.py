"""Mission formulations from TOML (``formulations/mission_ch5.toml``).

A formulation fixes the network generator, the objective, the cost factors
Phi1..Phi5 of (5-5) and per-solver settings; each table becomes the frozen
configuration object it names, so a misspelt key is an error, not a silent
default.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from armpa_opt.core.errors import ConfigError, InputError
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


def _build(cls: type, table: dict, where: str) -> Any:
    known = {f.name for f in fields(cls)}
    unknown = set(table) - known
    if unknown:
        raise ConfigError(where, f"unknown key(s) {', '.join(sorted(unknown))}")
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in table.items()}
    try:
        return cls(**values)
    except TypeError as exc:
        raise ConfigError(where, str(exc)) from None


def load_formulation(path: str | Path) -> MissionFormulation:
    """Read a mission formulation TOML.

    Raises:
        InputError: If the file is not valid TOML.
        ConfigError: Naming the table and key of an invalid value.
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p.name}: not valid TOML ({exc})") from None
    unknown = set(data) - {"objective", "network", "phi", "solvers"}
    if unknown:
        raise ConfigError(p.name, f"unknown table(s) {', '.join(sorted(unknown))}")
    objective = data.get("objective", "book")
    if objective not in OBJECTIVES:
        raise ConfigError("objective", f"must be one of {', '.join(OBJECTIVES)}")
    solvers = data.get("solvers", {})
    from armpa_opt.mission.solvers import REGISTRY

    for name, table in solvers.items():
        REGISTRY.get(name)(**table)  # validates the names and values now
    return MissionFormulation(
        objective=objective,
        network=_build(NetworkConfig, data.get("network", {}), "network"),
        phi=_build(CostWeights, data.get("phi", {}), "phi"),
        solvers={k: dict(v) for k, v in solvers.items()},
    )
