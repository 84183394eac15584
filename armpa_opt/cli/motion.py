"""``armpa motion``: plan one leg with any registered motion solver (book ch. 6)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from armpa_opt.cli.common import (
    choice_enum,
    command_group,
    make_solver,
    print_json,
    solver_settings,
    value_of,
)
from armpa_opt.cli.currents import CURRENT_HELP
from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.rng import check_seed
from armpa_opt.motion.scenarios import SCENARIOS
from armpa_opt.motion.solvers import REGISTRY

app = command_group("Motion planning of one leg (book ch. 6).")

MotionSolverName = choice_enum("MotionSolverName", list(REGISTRY))
ScenarioName = choice_enum("ScenarioName", list(SCENARIOS))
Kinematics = choice_enum("Kinematics", ["crab", "book"])
VehicleKind = choice_enum("VehicleKind", ["remus-100", "none"])

COORDINATE_LIMIT = 1e7
"""Largest |x| or |y| of a leg end, metres: a quarter of the Earth's circumference."""


def parse_point(text: str, name: str) -> np.ndarray:
    """``"x,y,z"`` → array, with a clear error."""
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(name, f"expected x,y,z in metres, got {text!r}") from None
    if len(vals) != 3 or not np.all(np.isfinite(vals)):
        raise ConfigError(name, f"expected three finite numbers x,y,z, got {text!r}")
    if max(abs(vals[0]), abs(vals[1])) > COORDINATE_LIMIT:
        # past this a local east/north frame means nothing, and lengths overflow
        raise ConfigError(name, f"x and y must be within ±{COORDINATE_LIMIT:g} m of the "
                          f"map's origin, got {text!r}")
    return np.array(vals)


def leg_current(text: str, a: np.ndarray, b: np.ndarray, bounds: tuple, anchored: bool,
                vortex_extent: tuple) -> Any:
    """The current of a leg from a ``--current`` value.

    An analytic field is built as before the datasets came (vortices over
    ``vortex_extent``, seed 0 unless given). A dataset is read for the leg's
    window ``bounds`` in the map's frame (the Whitsunday window when ``anchored``,
    else the data's own); the leg problem then cuts the window to the data, checks
    that the data covers the leg and makes the data's land land of the window. No
    field may exceed :data:`~armpa_opt.world.world.MAX_CURRENT_SPEED` over the window.

    Raises:
        ConfigError: For a bad ``--current`` value or a field too fast over ``bounds``.
        InputError: For a missing or unreadable dataset.
    """
    from armpa_opt.cli.currents import current_config
    from armpa_opt.world.world import (
        build_current,
        check_current_speed,
        open_dataset_current,
        whitsunday_window,
    )

    cc = current_config(text, vortex_seed=0)
    depths = (float(min(a[2], b[2])), float(max(a[2], b[2])))
    if cc.kind == "netcdf":
        field = open_dataset_current(cc.path, cc, frame=whitsunday_window() if anchored else None,
                                     bounds=bounds, depths=depths, settings="--current")
    else:
        field = build_current(cc, extent=vortex_extent)
    check_current_speed(field, bounds, depths, kind=cc.kind, field="--current",
                        what="the leg window")
    return field


def build_vehicle(base: Any, kind: str, speed: float | None, settings: dict[str, Any]):
    """The vehicle of a leg: a base model, ``--speed`` and ``vehicle.*`` settings."""
    from pydantic import ValidationError

    from armpa_opt.world import Vehicle
    from armpa_opt.world.config import validation_to_config_error

    if speed is not None and not (math.isfinite(speed) and speed > 0):
        raise ConfigError("--speed", f"must be a finite speed > 0 m/s, got {speed}")
    values = base.model_dump()
    if kind == "none":
        values = Vehicle.point(values["speed"], values["depth_min"],
                               values["depth_max"]).model_dump()
    if speed is not None:
        values["speed"] = speed
        if "u_max" not in settings and math.isfinite(values["u_max"]):
            values["u_max"] = max(values["u_max"], speed)
    values.update(settings)
    try:
        return Vehicle.model_validate(values)
    except ValidationError as exc:
        raise validation_to_config_error(exc, Vehicle, "vehicle") from None


@app.command("solvers")
def list_solvers(
    json: Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")] = False,
) -> None:
    """List the registered motion solvers and their capabilities."""
    from armpa_opt.cli.common import solver_table

    solver_table(REGISTRY, json)


SolverOpt = Annotated[MotionSolverName, typer.Option("--solver", "-s", help="Motion solver.")]
ScenarioOpt = Annotated[
    ScenarioName | None, typer.Option("--scenario", help="A book scenario (6.4).")
]
ScenarioSeedOpt = Annotated[
    int | None,
    typer.Option("--scenario-seed", help="Seed of the scenario's instance (default: --seed)."),
]
SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the solver's random choices.")]
StartOpt = Annotated[str | None, typer.Option("--start", help="Leg start x,y,z in m.")]
GoalOpt = Annotated[str | None, typer.Option("--goal", help="Leg goal x,y,z in m.")]
SpeedOpt = Annotated[
    float | None, typer.Option("--speed", help="Water-referenced speed in m/s.")
]
VehicleOpt = Annotated[
    VehicleKind,
    typer.Option("--vehicle", help="remus-100 (book limits) or none (a point vehicle without "
                 "surge, sway and yaw-rate limits)."),
]
CurrentOpt = Annotated[str, typer.Option("--current", help=CURRENT_HELP)]
MapOpt = Annotated[
    str, typer.Option("--map", help="default (Whitsunday) | none | FILE (.npz or image).")
]
KinematicsOpt = Annotated[
    Kinematics, typer.Option("--kinematics", help="Ground-speed model (SPEC 3.2).")
]
TimeLimitOpt = Annotated[
    float | None, typer.Option("--time-limit", help="Wall-clock limit in s.")
]
ConfigOpt = Annotated[
    Path | None,
    typer.Option("--config", help="TOML file of solver settings (and a [vehicle] table)."),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", help="Setting KEY=VALUE (TOML value), e.g. pop_size=40 or "
                 "vehicle.sway_max=0.8; repeatable."),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")]
PlotOpt = Annotated[Path | None, typer.Option("--plot", help="Save a figure of the path (PNG).")]
ThreeDOpt = Annotated[bool, typer.Option("--3d", help="Add a 3-D view to the figure.")]


@app.command("solve")
def solve(
    solver: SolverOpt = "de",  # type: ignore[assignment]
    scenario: ScenarioOpt = None,
    scenario_seed: ScenarioSeedOpt = None,
    seed: SeedOpt = 0,
    start: StartOpt = None,
    goal: GoalOpt = None,
    speed: SpeedOpt = None,
    vehicle: VehicleOpt = "remus-100",  # type: ignore[assignment]
    current: CurrentOpt = "none",
    map_: MapOpt = "default",
    kinematics: KinematicsOpt = "crab",  # type: ignore[assignment]
    time_limit: TimeLimitOpt = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
    as_json: JsonOpt = False,
    plot: PlotOpt = None,
    three_d: ThreeDOpt = False,
) -> None:
    """Plan one leg and report its time, length, violations and effort."""
    from armpa_opt._api import solve_leg
    from armpa_opt.cli.common import check_out_path
    from armpa_opt.core.result import solve_row
    from armpa_opt.motion.metrics import violations_of

    cls = REGISTRY.get(value_of(solver))
    cls.check_available()
    settings = solver_settings(config, sets)
    vehicle_settings = settings.pop("vehicle", {})
    if not isinstance(vehicle_settings, dict):
        raise ConfigError("vehicle", "must be a table of vehicle settings, e.g. "
                          "--set vehicle.speed=2.0")
    instance = make_solver(cls, settings)
    for value, option in ((seed, "--seed"), (scenario_seed, "--scenario-seed")):
        check_seed(value, option, optional=True)
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise ConfigError("--time-limit", f"must be a finite number of seconds > 0, "
                          f"got {time_limit}")
    if plot is not None:
        check_out_path(plot, "--plot")
    kin = value_of(kinematics)
    leg = _leg(value_of(scenario), scenario_seed if scenario_seed is not None else seed,
               start, goal, speed, value_of(vehicle), vehicle_settings, current, map_, kin)
    result = solve_leg(leg.problem, solver=instance, seed=seed, time_limit=time_limit)
    if plot is not None:
        from armpa_opt.motion.plot import save_leg_figure

        save_leg_figure(leg.problem, {result.solver: result}, plot, three_d=three_d,
                        grid=leg.grid)
    m = dict(result.metrics)
    row = solve_row(
        result, layer="motion", instance=leg.instance, seed=seed, settings=instance.config,
        problem={"objective": leg.problem.objective, "kinematics": kin,
                 "vehicle": leg.problem.vehicle.model_dump()},
    )
    row["violations"] = violations_of(m) if m else {}
    if as_json:
        print_json(row)
        return
    typer.echo(f"{row['solver']}: {row['status']}  " + (
        f"T = {row['path_time']:.1f} s  L = {row['length']:.0f} m  "
        f"collision-free = {row['collision_free']}  cost = {row['cost']:.1f}" if m else
        result.message))
    typer.echo(f"  evaluations {row['evaluations']}, CPU {row['cpu_time']:.2f} s")


@dataclass(frozen=True)
class _LegRequest:
    problem: Any
    grid: Any
    instance: str


def _leg(scenario: str | None, scenario_seed: int, start: str | None, goal: str | None,
         speed: float | None, vehicle: str, vehicle_settings: dict, current: str, map_: str,
         kinematics: str) -> _LegRequest:
    """The leg the user asked for: a book scenario or start/goal in a current and map."""
    from armpa_opt.motion.problem import make_leg_problem
    from armpa_opt.world import REMUS_100

    if scenario is not None:
        from armpa_opt.motion.scenarios import build_scenario

        if start is not None or goal is not None:
            raise InputError("give either --scenario or --start/--goal, not both")
        sc = build_scenario(scenario, scenario_seed)
        veh = build_vehicle(sc.world.vehicle, vehicle, speed, vehicle_settings)
        return _LegRequest(sc.problem(kinematics=kinematics, vehicle=veh), sc.world.grid,
                    f"scenario:{scenario},seed={scenario_seed}")
    if start is None or goal is None:
        raise InputError("give --start and --goal (x,y,z in m), or --scenario")
    a, b = parse_point(start, "--start"), parse_point(goal, "--goal")
    grid = _load_map(map_)
    extent = grid.extent if grid is not None else (
        min(a[0], b[0]) - 2000, max(a[0], b[0]) + 2000,
        min(a[1], b[1]) - 2000, max(a[1], b[1]) + 2000)
    veh = build_vehicle(REMUS_100, vehicle, speed, vehicle_settings)
    # the leg's ends checked against the map, and its window, before any current is read
    bounds = make_leg_problem(a, b, grid=grid, vehicle=veh, kinematics=kinematics).bounds
    field = leg_current(current, a, b, bounds, anchored=map_ == "default",
                        vortex_extent=extent)
    problem = make_leg_problem(a, b, grid=grid, current=field, vehicle=veh,
                               kinematics=kinematics)
    if grid is not None and field.has_land:
        grid = field.merge_land(grid)  # the figure shows the current's land as the planner did
    return _LegRequest(problem, grid, f"leg:{start}->{goal},current={current},map={map_}")


def _load_map(spec: str):
    from armpa_opt.world import GridMap, whitsunday_map

    if spec == "none":
        return None
    if spec == "default":
        return whitsunday_map()
    p = Path(spec)
    if not p.exists():
        raise InputError(f"--map {spec}: file does not exist (or give 'default' or 'none')")
    if not p.is_file():
        raise InputError(f"--map {spec}: is a folder; give a map file")
    if p.suffix == ".npz":
        return GridMap.load(p)
    from armpa_opt.world import map_from_image

    return map_from_image(p)
