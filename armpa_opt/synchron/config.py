"""The ARMPA mission configuration (``formulations/armpa_ch7.toml``) and its validation."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.io import read_toml
from armpa_opt.mission.generate import generate_network
from armpa_opt.mission.network import OperationNetwork
from armpa_opt.synchron.harness import Synchron, SynchronConfig
from armpa_opt.world.config import WorldConfig, validation_to_config_error
from armpa_opt.world.world import World, build_world


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class NetworkSection(_Strict):
    """How the operation network of a mission is drawn (book 7.3.1)."""

    nodes_min: int = Field(30, ge=3, le=300)
    nodes_max: int = Field(50, ge=3, le=300)
    n_tasks: int = Field(30, ge=0, le=1000)
    neighbours_mean: float = Field(3.0, gt=0, le=50)
    neighbours_sd: float = Field(1.0, ge=0, le=50)
    budget: float = Field(14_400.0, gt=0, description="T_nabla, seconds")

    @model_validator(mode="after")
    def _range(self) -> NetworkSection:
        if self.nodes_max < self.nodes_min:
            raise ValueError(
                f"nodes_max ({self.nodes_max}) must be >= nodes_min ({self.nodes_min})"
            )
        return self


class LoopSection(_Strict):
    """Settings of the Synchron loop (see :class:`SynchronConfig`)."""

    objective: str = Field("book", pattern="^(book|orienteering)$")
    late_tolerance: float = Field(0.0, ge=0)
    time_reserve: float = Field(0.03, ge=0, lt=1)
    adapt_speed: bool = True
    obstacle_margin: float = Field(20.0, ge=0, le=1000)
    update_period: float = Field(120.0, gt=0)
    replan_iterations: int = Field(40, ge=1, le=10_000)
    mission_time_limit: float = Field(20.0, gt=0)
    kinematics: str = Field("crab", pattern="^(crab|book)$")
    samples: int = Field(80, ge=10, le=2000)
    concurrent: bool = False


class SolverSection(_Strict):
    """Solvers by registry name, with configuration overrides."""

    mission: str = "de"
    motion: str = "de"
    mission_options: dict[str, Any] = Field(default_factory=dict)
    motion_options: dict[str, Any] = Field(default_factory=dict)


def chapter7_world() -> WorldConfig:
    """The world of the book's chapter-7 missions (``formulations/armpa_ch7.toml``)."""
    return WorldConfig.model_validate(
        {
            "obstacles": {
                "n_static": 1,
                "n_buoyant": 1,
                "radius_min": 40.0,
                "radius_max": 100.0,
                "sonar_range": 600.0,
                "sonar_noise": 5.0,
            },
        }
    )


class ArmpaConfig(_Strict):
    """A whole ARMPA mission: world, network, loop and solvers (defaults: chapter 7)."""

    seed: int = Field(0, ge=0, lt=2**32)
    world: WorldConfig = Field(default_factory=chapter7_world)
    network: NetworkSection = Field(default_factory=NetworkSection)
    loop: LoopSection = Field(default_factory=LoopSection)
    solvers: SolverSection = Field(default_factory=SolverSection)


def read_config(path: str | Path | None) -> ArmpaConfig:
    """Read and validate an ARMPA TOML file (``None``: the built-in defaults).

    Raises:
        InputError: If the file is missing, unreadable, empty or not valid TOML.
        ConfigError: Naming the dotted field of an unknown key or a wrong value.
    """
    if path is None:
        return ArmpaConfig()
    data = read_toml(path)
    try:
        return ArmpaConfig.model_validate(data)
    except ValidationError as exc:
        raise validation_to_config_error(exc, ArmpaConfig, "") from None


def _child(root: int, index: int) -> int:
    ss = np.random.SeedSequence(root, spawn_key=(index,))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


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
    if not (isinstance(root, int) and 0 <= root < 2**32):
        raise ConfigError("seed", f"must be an integer in [0, 2^32), got {root!r}")
    world = build_world(cfg.world.model_copy(update={"seed": _child(root, 0)}), base_dir=base_dir)
    rng = np.random.default_rng(_child(root, 1))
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
    loop = cfg.loop
    sync_cfg = SynchronConfig(
        objective=loop.objective,
        late_tolerance=loop.late_tolerance,
        time_reserve=loop.time_reserve,
        adapt_speed=loop.adapt_speed,
        obstacle_margin=loop.obstacle_margin,
        update_period=loop.update_period,
        replan_iterations=loop.replan_iterations,
        mission_time_limit=loop.mission_time_limit,
        kinematics=loop.kinematics,
        samples=loop.samples,
        concurrent=loop.concurrent,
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
        config=sync_cfg,
        mission_options=(
            cfg.solvers.mission_options if mission_name == cfg.solvers.mission else {}
        ),
        motion_options=cfg.solvers.motion_options if motion_name == cfg.solvers.motion else {},
    )
    return world, net, harness
