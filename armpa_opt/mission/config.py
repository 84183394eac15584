"""Mission formulations from TOML (``formulations/mission_ch5.toml``).

A formulation fixes the network generator, the objective, the cost factors
Phi1..Phi5 of (5-5) and per-solver settings. It is read by the one config
loader (:mod:`armpa_opt.core.config`): a misspelt key or a bad value is a
:class:`~armpa_opt.core.errors.ConfigError` naming its table and key, and
keys left out of ``objective``, ``[network]`` and ``[phi]`` take the values of
the shipped ``mission_ch5.toml``. The ``[solvers.NAME]`` tables are checked
by building each solver with its settings when the file is read.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from armpa_opt.core.config import StrictModel, merge_defaults, read_model, shipped_table
from armpa_opt.mission.evaluate import CostWeights
from armpa_opt.mission.generate import NetworkConfig

__all__ = ["MissionFormulation", "load_formulation"]


class MissionFormulation(StrictModel):
    """A parsed formulation (defaults: the shipped ``mission_ch5.toml``).

    Attributes:
        objective: ``"book"`` or ``"orienteering"``.
        network: Generator settings.
        phi: Cost factors of (5-5).
        solvers: Per-solver configuration overrides (``get_solver(name, **solvers[name])``).
    """

    objective: Literal["book", "orienteering"]
    network: NetworkConfig
    phi: CostWeights
    solvers: dict[str, dict[str, Any]] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _book_defaults(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        # solver settings live with the solvers: only the problem's keys are filled in
        book = shipped_table("mission_ch5")
        return merge_defaults({k: book[k] for k in ("objective", "network", "phi")}, data)

    @field_validator("solvers", mode="after")
    @classmethod
    def _solvers_accept_their_settings(cls, solvers: dict[str, dict[str, Any]]):
        from armpa_opt.mission.solvers import REGISTRY

        for name, settings in solvers.items():
            REGISTRY.build(name, settings, where=name)
        return solvers

    def solver(self, name: str):
        """The solver ``name`` configured as the formulation says."""
        from armpa_opt.mission.solvers import get_solver

        return get_solver(name, **self.solvers.get(name, {}))


def load_formulation(path: str | Path) -> MissionFormulation:
    """Read a mission formulation TOML.

    Raises:
        InputError: If the file is missing, unreadable, empty or not valid TOML.
        ConfigError: Naming the table and key of an invalid value.
    """
    return read_model(path, MissionFormulation)
