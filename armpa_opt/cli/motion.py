"""`armpa motion` commands: plan one leg with any registered motion solver."""

from __future__ import annotations

import re

import numpy as np
import typer

from armpa_opt.cli.common import print_json
from armpa_opt.core.errors import ConfigError, InputError

app = typer.Typer(help="motion commands.", no_args_is_help=True)


def parse_point(text: str, name: str) -> np.ndarray:
    """``"x,y,z"`` → array, with a clear error."""
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(name, f"expected x,y,z in metres, got {text!r}") from None
    if len(vals) != 3 or not np.all(np.isfinite(vals)):
        raise ConfigError(name, f"expected three finite numbers x,y,z, got {text!r}")
    return np.array(vals)


def parse_current(text: str, extent=(0.0, 10_000.0, 0.0, 10_000.0)):
    """Parse ``none``, ``uniform:u=..,v=..[,w=..]``, ``shear:k=..``, ``vortices:seed=..``."""
    from armpa_opt.world import NoCurrent, ShearCurrent, UniformCurrent, VortexCurrent

    kind, _, rest = text.strip().partition(":")
    params: dict[str, float] = {}
    if rest:
        for item in rest.split(","):
            m = re.fullmatch(r"\s*([a-z_]+)\s*=\s*([-+0-9.eE]+)\s*", item)
            if not m:
                raise ConfigError("--current", f"malformed parameter {item!r} in {text!r}")
            try:
                params[m.group(1)] = float(m.group(2))
            except ValueError:
                raise ConfigError("--current", f"not a number in {item!r}") from None
    allowed = {"none": set(), "uniform": {"u", "v", "w"}, "shear": {"k"},
               "vortices": {"seed", "speed", "count"}}
    if kind not in allowed:
        raise ConfigError("--current", f"kind must be one of {', '.join(allowed)}, got {kind!r}")
    extra = set(params) - allowed[kind]
    if extra:
        raise ConfigError("--current", f"{kind} takes {sorted(allowed[kind]) or 'no parameters'}"
                          f", got {sorted(extra)}")
    if kind == "none":
        return NoCurrent()
    if kind == "uniform":
        return UniformCurrent(params.get("u", 0.0), params.get("v", 0.0), params.get("w", 0.0))
    if kind == "shear":
        if "k" not in params:
            raise ConfigError("--current", "shear needs k, e.g. shear:k=0.002")
        return ShearCurrent(params["k"])
    return VortexCurrent.random(
        extent, n_vortices=int(params.get("count", 6)), speed_max=params.get("speed", 1.0),
        seed=int(params.get("seed", 0)),
    )


@app.command("solvers")
def list_solvers() -> None:
    """List the registered motion solvers."""
    from armpa_opt.motion.solvers import REGISTRY

    for name in REGISTRY:
        cls = REGISTRY.get(name)
        typer.echo(f"{name:12s} {cls.__doc__.splitlines()[0] if cls.__doc__ else ''}")


@app.command("solve")
def solve(
    solver: str = typer.Option("de", "--solver", help="registered motion solver"),
    scenario: str = typer.Option(None, "--scenario", help="ch6-s1 | ch6-s2"),
    seed: int = typer.Option(0, "--seed", help="seed of the scenario and the solver"),
    start: str = typer.Option(None, "--start", help="x,y,z in metres"),
    goal: str = typer.Option(None, "--goal", help="x,y,z in metres"),
    speed: float = typer.Option(2.5, "--speed", help="water-referenced speed, m/s"),
    current: str = typer.Option("none", "--current", help="none | uniform:u=..,v=.. | "
                                "shear:k=.. | vortices:seed=.."),
    map_: str = typer.Option("default", "--map", help="default | none | FILE (.npz or image)"),
    kinematics: str = typer.Option("crab", "--kinematics", help="crab | book"),
    time_limit: float = typer.Option(None, "--time-limit", help="seconds"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
    plot: str = typer.Option(None, "--plot", help="save a figure of the path (PNG)"),
    three_d: bool = typer.Option(False, "--3d", help="add a 3-D view to the figure"),
) -> None:
    """Plan one leg and report its time, length, violations and effort."""
    from armpa_opt.motion.metrics import violations_of
    from armpa_opt.motion.problem import make_leg_problem
    from armpa_opt.motion.solvers import REGISTRY
    from armpa_opt.world import Vehicle

    cls = REGISTRY.get(solver)
    cls.check_available()
    if scenario is not None:
        from armpa_opt.motion.scenarios import build_scenario

        sc = build_scenario(scenario, seed)
        problem = sc.problem(kinematics=kinematics)
        world_grid = sc.world.grid
    else:
        if start is None or goal is None:
            raise InputError("give --start and --goal (x,y,z), or --scenario")
        a, b = parse_point(start, "--start"), parse_point(goal, "--goal")
        grid = _load_map(map_)
        extent = grid.extent if grid is not None else (
            min(a[0], b[0]) - 2000, max(a[0], b[0]) + 2000,
            min(a[1], b[1]) - 2000, max(a[1], b[1]) + 2000)
        field = parse_current(current, extent)
        try:
            vehicle = Vehicle(speed=speed, u_max=max(2.7, speed))
        except ValueError as exc:
            raise ConfigError("--speed", str(exc).splitlines()[-1]) from None
        problem = make_leg_problem(a, b, grid=grid, current=field, vehicle=vehicle,
                                   kinematics=kinematics)
        world_grid = grid
    result = cls().solve(problem, seed=seed, time_limit=time_limit)
    if plot:
        from armpa_opt.motion.plot import save_leg_figure

        save_leg_figure(problem, {solver: result}, plot, three_d=three_d, grid=world_grid)
    m = dict(result.metrics)
    row = {
        "solver": solver,
        "status": result.status.value,
        "path_time": m.get("path_time"),
        "length": m.get("length"),
        "collision_free": m.get("collision_free"),
        "feasible": m.get("feasible"),
        "violations": violations_of(m) if m else {},
        "cost": m.get("cost"),
        "min_clearance_coast": m.get("min_clearance_coast"),
        "min_clearance_obstacles": m.get("min_clearance_obstacles"),
        "wall_time": result.stats.wall_time,
        "cpu_time": result.stats.cpu_time,
        "evaluations": result.stats.evaluations,
        "iterations": result.stats.iterations,
        "message": result.message,
    }
    if as_json:
        print_json(row)
        return
    typer.echo(f"{solver}: {row['status']}  " + (
        f"T = {row['path_time']:.1f} s  L = {row['length']:.0f} m  "
        f"collision-free = {row['collision_free']}  cost = {row['cost']:.1f}" if m else
        result.message))
    typer.echo(f"  evaluations {row['evaluations']}, CPU {row['cpu_time']:.2f} s")


def _load_map(spec: str):
    from pathlib import Path

    from armpa_opt.world import GridMap, whitsunday_map

    if spec == "none":
        return None
    if spec == "default":
        return whitsunday_map()
    p = Path(spec)
    if not p.is_file():
        raise InputError(f"--map: file not found: {spec}")
    if p.suffix == ".npz":
        return GridMap.load(p)
    from armpa_opt.world import map_from_image

    return map_from_image(p)
