"""The book's two motion-planning scenarios (6.4), built from a seed.

* ``ch6-s1`` — currents only: a 3.5 × 3.5 km open-water window (the book's
  350 × 350 grid) with a multi-layer Lamb–Oseen field whose parameters take
  a Gaussian random-walk step (noise drawn in 0.15–0.7) at each of 4 time
  steps over the leg; the leg crosses the window diagonally.
* ``ch6-s2`` — currents + the real Whitsunday map + uncertain static and
  buoyant obstacles; |υ| = 2.5 m/s and an expected leg time
  ``T_ε = 1800 s``. The leg is drawn in open water 2.8–3.8 km long, preferring
  legs whose straight line crosses coast so the map matters.

For a one-shot solve (:meth:`Scenario.problem`) the planner knows every
obstacle as a noisy survey estimate (range unlimited, the sonar's noise);
:meth:`Scenario.simulate` runs the leg online with the real sonar range, so
obstacles appear as they come into view. The parameters are read from the
shipped ``formulations/motion_ch6_s1.toml`` and ``motion_ch6_s2.toml``
(:data:`DEFAULTS`); nothing here repeats them.

* ``zermelo`` — the classic shear benchmark (SPEC 3.6) from
  ``formulations/zermelo.toml`` (:func:`load_zermelo`): a leg of length ``D``
  along x in the shear ``u = k·y`` at speed ``V``, whose optimal time is the
  closed form of :func:`armpa_opt.motion.analytic.zermelo_shear_time`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from armpa_opt.core.config import StrictModel, merge_defaults, read_model, shipped_table, validate
from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.resources import formulation_path
from armpa_opt.core.rng import spawn_seeds
from armpa_opt.motion.problem import LegProblem, make_leg_problem
from armpa_opt.world import ObstacleSet, ShearCurrent, Sonar, Vehicle, World, build_world

SCENARIOS = ("ch6-s1", "ch6-s2")

SCENARIO_FILES = {"ch6-s1": "motion_ch6_s1", "ch6-s2": "motion_ch6_s2"}
"""The shipped formulation of each built-in scenario."""


def _scenario_table(name: str) -> dict[str, Any]:
    return shipped_table(SCENARIO_FILES[name], "scenario")


class ScenarioConfig(StrictModel):
    """Parameters of a scenario (the ``[scenario]`` table of a formulation).

    Keys left out take the values of the shipped file of the same ``name``
    (``ch6-s1``, ``ch6-s2``); a scenario of another name starts from ``ch6-s1``.
    """

    name: str
    map: Literal["none", "whitsunday"] = Field(
        description="'none' (open water) or 'whitsunday'")
    window_km: float = Field(gt=0.0, le=10.0)
    speed: float = Field(gt=0.0, le=10.0)
    expected_time: float = Field(gt=0.0)
    current_steps: int = Field(ge=1, le=100)
    current_speed_max: float = Field(gt=0.0, le=5.0)
    noise_min: float = Field(ge=0.0, le=5.0)
    noise_max: float = Field(ge=0.0, le=5.0)
    vortices_min: int = Field(ge=1, le=50)
    vortices_max: int = Field(ge=1, le=50)
    update_period: float = Field(gt=0.0)
    n_static: int = Field(ge=0, le=50)
    n_buoyant: int = Field(ge=0, le=50)
    leg_min: float = Field(gt=0.0)
    leg_max: float = Field(gt=0.0)
    depth: float = Field(ge=0.0, le=100.0)
    sonar_range: float = Field(gt=0.0)
    sonar_noise: float = Field(ge=0.0)

    @model_validator(mode="before")
    @classmethod
    def _shipped_defaults(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        name = data.get("name")
        base = name if isinstance(name, str) and name in SCENARIO_FILES else SCENARIOS[0]
        table = _scenario_table(base)
        table.pop("name")  # a scenario's name is its own, never a default
        return merge_defaults(table, data)


class _ShippedScenarios(Mapping[str, ScenarioConfig]):
    """The built-in scenarios, each read from its shipped formulation file."""

    def __getitem__(self, name: str) -> ScenarioConfig:
        if name not in SCENARIO_FILES:
            raise KeyError(name)
        return validate(ScenarioConfig, _scenario_table(name), "scenario")

    def __iter__(self) -> Iterator[str]:
        return iter(SCENARIO_FILES)

    def __len__(self) -> int:
        return len(SCENARIO_FILES)


DEFAULTS: Mapping[str, ScenarioConfig] = _ShippedScenarios()
"""Built-in scenario parameters, read from ``motion_ch6_s1.toml`` / ``motion_ch6_s2.toml``."""


@dataclass(frozen=True, eq=False)
class Scenario:
    """A seeded scenario: the world, the leg, the true obstacles and the sensor.

    Attributes:
        config: The scenario parameters.
        seed: Root seed it was built from.
        world: Map, true current, vehicle, sonar.
        start: Leg start ``(x, y, z)``.
        goal: Leg goal.
        t0: Start time of the leg (s).
        truth: True obstacles of the leg.
        survey: Obstacles as the planner knows them before departure.
    """

    config: ScenarioConfig
    seed: int
    world: World
    start: np.ndarray
    goal: np.ndarray
    t0: float
    truth: ObstacleSet
    survey: ObstacleSet
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """Scenario name (``ch6-s1`` or ``ch6-s2``)."""
        return self.config.name

    @property
    def expected_time(self) -> float:
        """The leg's expected time ``T_ε`` (s)."""
        return self.config.expected_time

    def problem(self, **options: Any) -> LegProblem:
        """The leg problem at departure (obstacles as surveyed; ``vehicle`` may be overridden)."""
        options.setdefault("vehicle", self.world.vehicle)
        return make_leg_problem(
            self.start, self.goal, t0=self.t0, grid=self.world.grid,
            current=self.world.current, obstacles=self.survey,
            window_size=self.config.window_km * 1e3, name=self.name, **options,
        )

    def simulate(self, solver, *, budget: int | None = None, update_period: float | None = None,
                 replan_solver=None, **options: Any):
        """Execute the leg with online re-planning (:func:`.replan.simulate_leg`)."""
        from armpa_opt.motion.replan import simulate_leg

        period = update_period or self.config.update_period / 2.0
        return simulate_leg(
            self.world, self.start, self.goal, self.t0, solver, self.world.sonar, period,
            np.random.default_rng(spawn_seeds(self.seed, 4)[3]), truth=self.truth,
            budget=budget, replan_solver=replan_solver,
            problem_options={"window_size": self.config.window_km * 1e3, **options},
        )


def load_scenario_config(path: str | Path) -> ScenarioConfig:
    """Read the ``[scenario]`` table of a formulation TOML.

    Raises:
        InputError: Missing file or invalid TOML.
        ConfigError: Unknown key or out-of-range value.
    """
    return read_model(path, ScenarioConfig, table="scenario")


def _pick_leg(world: World, cfg: ScenarioConfig, rng: np.random.Generator):
    grid = world.grid
    xmin, xmax, ymin, ymax = grid.extent
    best, best_score = None, -1.0
    for _ in range(400):
        a = rng.uniform([xmin, ymin], [xmax, ymax])
        ang = rng.uniform(0, 2 * np.pi)
        d = rng.uniform(cfg.leg_min, cfg.leg_max)
        b = a + d * np.array([np.cos(ang), np.sin(ang)])
        ends = np.stack([a, b])
        if not (grid.contains(ends).all() and (grid.clearance_at(ends) > 60.0).all()):
            continue
        line = a + np.linspace(0, 1, 200)[:, None] * (b - a)
        land = float(np.mean(~grid.is_water(line)))
        # prefer legs whose straight line crosses some coast, but not mostly land
        score = land if land <= 0.25 else 0.0
        if score > best_score:
            best, best_score = (a, b), score
        if 0.03 <= land <= 0.25:
            break
    if best is None:
        raise InputError("could not place a leg in open water on this map")
    a, b = best
    return np.array([*a, cfg.depth]), np.array([*b, cfg.depth])


def build_scenario(name_or_config: str | ScenarioConfig, seed: int = 0) -> Scenario:
    """Build a scenario from its name (``ch6-s1``, ``ch6-s2``) or a config, and a seed.

    Raises:
        ConfigError: Unknown scenario name or negative seed.
    """
    if isinstance(name_or_config, ScenarioConfig):
        cfg = name_or_config
    else:
        if name_or_config not in DEFAULTS:
            raise ConfigError("scenario", f"must be one of {', '.join(SCENARIOS)}, "
                              f"got {name_or_config!r}")
        cfg = DEFAULTS[name_or_config]
    if not isinstance(seed, int) or seed < 0:
        raise ConfigError("seed", f"must be an integer >= 0, got {seed!r}")
    s_world, s_leg, s_obs, _ = spawn_seeds(seed, 4)
    rng = np.random.default_rng(s_leg)
    noise = float(rng.uniform(cfg.noise_min, max(cfg.noise_max, cfg.noise_min)))
    n_vort = int(rng.integers(cfg.vortices_min, max(cfg.vortices_max, cfg.vortices_min) + 1))
    leg_time = cfg.leg_max / cfg.speed
    if cfg.map == "none":
        side = cfg.window_km
        map_cfg = {"source": "none", "width_km": side, "height_km": side}
        # the leg spans the configured number of current steps
        period = leg_time / cfg.current_steps
    else:  # "whitsunday"
        map_cfg = {"source": "whitsunday"}
        period = cfg.update_period
    world = build_world({
        "seed": s_world,
        "map": map_cfg,
        "current": {
            "kind": "vortices", "count": n_vort, "noise": noise, "update_period": period,
            "horizon": period * (cfg.current_steps + 2), "speed_max": cfg.current_speed_max,
        },
        "obstacles": {
            "n_static": cfg.n_static, "n_buoyant": cfg.n_buoyant,
            "sonar_range": cfg.sonar_range, "sonar_noise": cfg.sonar_noise,
        },
        "vehicle": {"speed": cfg.speed},
    })
    if cfg.map == "none":
        side = cfg.window_km * 1e3
        jitter = rng.uniform(-150, 150, size=4)
        start = np.array([0.1 * side + jitter[0], 0.1 * side + jitter[1], cfg.depth])
        goal = np.array([0.9 * side + jitter[2], 0.9 * side + jitter[3], cfg.depth])
    else:
        start, goal = _pick_leg(world, cfg, rng)
    obs_rng = np.random.default_rng(s_obs)
    truth = world.leg_obstacles(start, goal, obs_rng, 0.0) if cfg.n_static + cfg.n_buoyant \
        else ObstacleSet()
    survey = Sonar(range_m=1e9, noise_std=cfg.sonar_noise).sense(truth, start, 0.0, obs_rng)
    return Scenario(cfg, seed, world, start, goal, 0.0, truth, survey,
                    {"noise": noise, "vortices": n_vort, "update_period": period})


# ---------------------------------------------------------------- the Zermelo shear leg


class ZermeloLegSection(StrictModel):
    """The ``[leg]`` table of ``zermelo.toml``: a leg along x in open water."""

    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    speed: float = Field(gt=0.0, le=10.0)
    kinematics: Literal["crab"] = "crab"
    map: Literal["none"] = "none"

    @model_validator(mode="after")
    def _along_x(self) -> ZermeloLegSection:
        # the closed form is that of a leg (0, 0) -> (D, 0) relative to the zero-current line
        if self.goal[1] != self.start[1] or self.goal[2] != self.start[2]:
            raise ValueError("start and goal must share y and z (a leg along x)")
        if not self.goal[0] > self.start[0]:
            raise ValueError("goal must lie east of start (x increasing)")
        if not 0.0 <= self.start[2] <= 100.0:
            raise ValueError(f"depth {self.start[2]:g} m must lie in [0, 100]")
        return self


class ShearSection(StrictModel):
    """The ``[current]`` table of ``zermelo.toml``: the linear shear ``u = k·(y − y_start)``."""

    kind: Literal["shear"] = "shear"
    k: float = Field(gt=0.0, le=0.1)


class ZermeloConfig(StrictModel):
    """The Zermelo validation leg (SPEC 3.6); the keys of ``formulations/zermelo.toml``."""

    leg: ZermeloLegSection
    current: ShearSection


@dataclass(frozen=True)
class ZermeloLeg:
    """A Zermelo shear leg, its leg problem and its closed-form optimal time.

    Attributes:
        config: The validated file.
    """

    config: ZermeloConfig

    @property
    def speed(self) -> float:
        """Water-referenced speed ``V`` (m/s)."""
        return self.config.leg.speed

    @property
    def distance(self) -> float:
        """Leg length ``D`` along x (m)."""
        return self.config.leg.goal[0] - self.config.leg.start[0]

    @property
    def k(self) -> float:
        """Shear rate ``k`` (1/s)."""
        return self.config.current.k

    @property
    def reference_time(self) -> float:
        """The optimal time ``T*`` of the closed form (:func:`.analytic.zermelo_shear_time`)."""
        from armpa_opt.motion.analytic import zermelo_shear_time

        return zermelo_shear_time(self.speed, self.distance, self.k)[0]

    def problem(self, **options: Any) -> LegProblem:
        """The leg problem: shear current, a point vehicle at ``V``, no map."""
        leg = self.config.leg
        options.setdefault("vehicle", Vehicle.point(leg.speed, 0.0, 100.0))
        options.setdefault("name", "zermelo")
        return make_leg_problem(
            leg.start, leg.goal, grid=None, current=ShearCurrent(self.k, y0=leg.start[1]),
            kinematics=leg.kinematics, **options,
        )


def load_zermelo(path: str | Path = "zermelo") -> ZermeloLeg:
    """Read a Zermelo leg file (default: the shipped ``formulations/zermelo.toml``).

    Raises:
        InputError: If the file is missing or not valid TOML.
        ConfigError: Unknown key or out-of-range value, named by its dotted path.
    """
    return ZermeloLeg(read_model(formulation_path(path, "zermelo file"), ZermeloConfig))
