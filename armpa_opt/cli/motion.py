"""``armpa motion``: plan one leg with any registered motion solver (book ch. 6)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from armpa_opt.cli.common import (
    CURRENT_HELP,
    JsonOpt,
    SolverSeedOpt,
    ThreeDOpt,
    TimeLimitOpt,
    check_seconds,
    choice_enum,
    command_group,
    make_solver,
    option_names,
    print_json,
    solver_settings,
    value_of,
)
from armpa_opt.core.catalog import catalog
from armpa_opt.core.errors import ConfigError
from armpa_opt.core.rng import check_seed

app = command_group("Motion planning of one leg (book ch. 6).")

MotionSolverName = choice_enum("MotionSolverName", sorted(catalog("motion")))
ScenarioName = choice_enum("ScenarioName", catalog("scenarios"))
Kinematics = choice_enum("Kinematics", ["crab", "book"])
Sampling = choice_enum("Sampling", ["table", "exact"])
VehicleKind = choice_enum("VehicleKind", ["remus-100", "none"])

LEG_OPTIONS = option_names("start", "goal", "scenario", "scenario_seed", "current", "map",
                           "vehicle", "speed", "kinematics", "current_sampling")
"""What :func:`armpa_opt.prepare_leg`'s errors call its arguments here: the options."""


@app.command("solvers")
def list_solvers(json: JsonOpt = False) -> None:
    """List the registered motion solvers and their capabilities."""
    from armpa_opt.cli.common import solver_table

    solver_table("motion", json)


SolverOpt = Annotated[MotionSolverName, typer.Option("--solver", "-s", help="Motion solver.")]
ScenarioOpt = Annotated[
    ScenarioName | None, typer.Option("--scenario", help="A book scenario (6.4).")
]
ScenarioSeedOpt = Annotated[
    int | None,
    typer.Option("--scenario-seed", help="Seed of the scenario's instance (default: --seed)."),
]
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
SamplingOpt = Annotated[
    Sampling,
    typer.Option("--current-sampling", help="How the planner reads a vortex current: table "
                 "(bicubic, error below 1e-4 of the speed, measured) or exact (analytic)."),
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
PlotOpt = Annotated[Path | None, typer.Option("--plot", help="Save a figure of the path (PNG).")]


@app.command("solve")
def solve(
    solver: SolverOpt = "de",  # type: ignore[assignment]
    scenario: ScenarioOpt = None,
    scenario_seed: ScenarioSeedOpt = None,
    seed: SolverSeedOpt = 0,
    start: StartOpt = None,
    goal: GoalOpt = None,
    speed: SpeedOpt = None,
    vehicle: VehicleOpt = "remus-100",  # type: ignore[assignment]
    current: CurrentOpt = "none",
    map_: MapOpt = "default",
    kinematics: KinematicsOpt = "crab",  # type: ignore[assignment]
    current_sampling: SamplingOpt = "table",  # type: ignore[assignment]
    time_limit: TimeLimitOpt = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
    as_json: JsonOpt = False,
    plot: PlotOpt = None,
    three_d: ThreeDOpt = False,
) -> None:
    """Plan one leg and report its time, length, violations and effort."""
    from armpa_opt._api import prepare_leg, solve_leg
    from armpa_opt.cli.common import check_out_path
    from armpa_opt.core.result import solve_row
    from armpa_opt.motion.metrics import violations_of
    from armpa_opt.motion.solvers import REGISTRY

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
    check_seconds(time_limit, "--time-limit")
    if plot is not None:
        check_out_path(plot, "--plot")
    kin = value_of(kinematics)
    leg = prepare_leg(start, goal, scenario=value_of(scenario),
                      scenario_seed=scenario_seed if scenario_seed is not None else seed,
                      current=current, map_=map_, vehicle=value_of(vehicle), speed=speed,
                      vehicle_settings=vehicle_settings, kinematics=kin, names=LEG_OPTIONS,
                      current_sampling=value_of(current_sampling))
    result = solve_leg(leg, solver=instance, seed=seed, time_limit=time_limit)
    if plot is not None:
        leg.plot(result, plot, three_d=three_d)
    m = dict(result.metrics)
    row = solve_row(
        result, layer="motion", instance=leg.instance, seed=seed, settings=instance.config,
        problem={"objective": leg.problem.objective, "kinematics": kin,
                 "current_sampling": leg.problem.current_sampling,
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
