"""The ARMPA mission configuration (``formulations/armpa_ch7.toml``) and its validation.

The shipped ``armpa_ch7.toml`` is the one place the chapter-7 defaults are
written: keys a file (or a caller) leaves out of ``[network]``, ``[loop]`` and
``[solvers]`` take its values, and a file without ``[world]`` flies its world
(:func:`chapter7_world`). A ``[world]`` table that is given is a whole world:
its own omitted keys take the world schema's defaults (``whitsunday.toml``).
The solver option tables are checked when the file is read, by building each
named solver with them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from armpa_opt.core.config import FromFormulation, StrictModel, read_model, shipped_table, validate
from armpa_opt.core.rng import SEED_LIMIT, check_seed, derive_seed
from armpa_opt.mission.generate import NetworkConfig, generate_network
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.synchron.harness import Synchron
from armpa_opt.synchron.settings import SynchronConfig
from armpa_opt.world.config import WorldConfig
from armpa_opt.world.world import World, build_world

__all__ = [
    "ArmpaConfig",
    "NetworkSection",
    "SolverSection",
    "build_mission",
    "chapter7_world",
    "read_config",
]

BOOK = "armpa_ch7"
"""The shipped formulation holding the chapter-7 defaults."""


class NetworkSection(FromFormulation):
    """How the operation network of a mission is drawn (book 7.3.1).

    The network of a mission has between ``nodes_min`` and ``nodes_max`` waypoints
    (drawn per seed); every other key is a setting of the generator,
    :class:`~armpa_opt.mission.generate.NetworkConfig`, and is checked by it, so a
    file is held to the bounds the generator holds every network to.
    """

    defaults_from = (BOOK, "network")

    nodes_min: int = Field(ge=3, le=300)
    nodes_max: int = Field(ge=3, le=300)
    n_tasks: int
    neighbours_mean: float
    neighbours_sd: float
    budget: float = Field(description="T_nabla, seconds")

    @model_validator(mode="after")
    def _range(self) -> NetworkSection:
        if self.nodes_max < self.nodes_min:
            raise ValueError(
                f"nodes_max ({self.nodes_max}) must be >= nodes_min ({self.nodes_min})"
            )
        for n in (self.nodes_min, self.nodes_max):  # the generator's own checks
            NetworkConfig(n_nodes=n, n_tasks=self.n_tasks, budget=self.budget,
                          neighbours_mean=self.neighbours_mean,
                          neighbours_sd=self.neighbours_sd)
        return self


def _check_options(layer: str, name: str, options: dict[str, Any]) -> None:
    """Build solver ``name`` of ``layer`` with ``options``, so a bad setting fails now."""
    if layer == "mission":
        from armpa_opt.mission.solvers import REGISTRY
    else:
        from armpa_opt.motion.solvers import REGISTRY
    REGISTRY.build(name, options, where=f"{layer}_options", name_field=layer)


class SolverSection(StrictModel):
    """Solvers by registry name, with configuration overrides.

    The shipped file's option tables belong to its solvers: a file naming
    another solver and no options runs that solver with its own defaults.
    """

    mission: str
    motion: str
    mission_options: dict[str, Any] = Field(default_factory=dict)
    motion_options: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _book_defaults(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        book = shipped_table(BOOK, "solvers")
        out = dict(data)
        for layer in ("mission", "motion"):
            out.setdefault(layer, book[layer])
            if out[layer] == book[layer]:
                out.setdefault(f"{layer}_options", book.get(f"{layer}_options", {}))
        return out

    @model_validator(mode="after")
    def _solvers_accept_their_options(self) -> SolverSection:
        _check_options("mission", self.mission, self.mission_options)
        _check_options("motion", self.motion, self.motion_options)
        return self


def chapter7_world() -> WorldConfig:
    """The world of the book's chapter-7 missions (``[world]`` of ``armpa_ch7.toml``)."""
    return validate(WorldConfig, shipped_table(BOOK, "world"), "world")


class ArmpaConfig(StrictModel):
    """A whole ARMPA mission: world, network, loop and solvers (defaults: ``armpa_ch7.toml``)."""

    seed: int = Field(ge=0, lt=SEED_LIMIT)
    world: WorldConfig = Field(default_factory=chapter7_world)
    network: NetworkSection = Field(default_factory=NetworkSection)
    loop: SynchronConfig = Field(default_factory=SynchronConfig)
    solvers: SolverSection = Field(default_factory=SolverSection)

    @model_validator(mode="before")
    @classmethod
    def _book_seed(cls, data: Any) -> Any:
        if isinstance(data, dict) and "seed" not in data:
            return {"seed": shipped_table(BOOK)["seed"], **data}
        return data


def read_config(path: str | Path | None) -> ArmpaConfig:
    """Read and validate an ARMPA TOML file (``None``: the shipped ``armpa_ch7.toml``).

    Raises:
        InputError: If the file is missing, unreadable, empty or not valid TOML.
        ConfigError: Naming the dotted field of an unknown key or a wrong value,
            e.g. ``solvers.motion_options.pop_siz``.
    """
    if path is None:
        return ArmpaConfig()
    return read_model(path, ArmpaConfig)


def build_mission(
    cfg: ArmpaConfig,
    *,
    seed: int | None = None,
    mission_solver: str | None = None,
    motion_solver: str | None = None,
    base_dir: Path | None = None,
) -> tuple[World, OperationNetwork, Synchron]:
    """World, network and harness of one mission; everything random derives from the seed.

    The seed (``cfg.seed`` unless given) fixes the world's current and obstacle
    draws, the network's size and topology, and the run itself.
    """
    root = cfg.seed if seed is None else seed
    check_seed(root)
    world = build_world(cfg.world.model_copy(update={"seed": derive_seed(root, 0)}),
                        base_dir=base_dir)
    rng = np.random.default_rng(derive_seed(root, 1))
    n = int(rng.integers(cfg.network.nodes_min, cfg.network.nodes_max + 1))
    net = generate_network(
        world.grid,
        n_nodes=n,
        seed=rng,
        budget=cfg.network.budget,
        speed=world.vehicle.speed,
        n_tasks=cfg.network.n_tasks,
        neighbours_mean=cfg.network.neighbours_mean,
        neighbours_sd=cfg.network.neighbours_sd,
    )
    # the options of the file belong to the file's solvers; another solver named
    # on top of the file runs with its own defaults
    mission_name = mission_solver or cfg.solvers.mission
    motion_name = motion_solver or cfg.solvers.motion
    harness = Synchron(
        world,
        net,
        mission_solver=mission_name,
        motion_solver=motion_name,
        config=cfg.loop,
        mission_options=(
            cfg.solvers.mission_options if mission_name == cfg.solvers.mission else {}
        ),
        motion_options=cfg.solvers.motion_options if motion_name == cfg.solvers.motion else {},
    )
    return world, net, harness
