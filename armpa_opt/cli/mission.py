"""`armpa mission` commands: generate operation networks and plan routes on them."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from armpa_opt.core.errors import ConfigError, InputError

app = typer.Typer(
    help="Mission planning on operation networks (book ch. 5).", no_args_is_help=True
)

NodesOpt = Annotated[
    int | None, typer.Option("--nodes", "-k", help="Generate a network of K waypoints.")
]
SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the network and the solver.")]
BudgetOpt = Annotated[
    float | None, typer.Option("--budget", help="Available time T_nabla, s (overrides).")
]


def _network(
    network: Path | None,
    orienteering: Path | None,
    nodes: int | None,
    seed: int,
    budget: float | None,
    endpoints: str | None,
):
    """The network the user asked for, and the map it lives on (or ``None``)."""
    from armpa_opt.mission import generate_network, load_network, load_orienteering
    from armpa_opt.mission.generate import default_mission_map

    given = [o for o in (network, orienteering, nodes) if o is not None]
    if len(given) > 1:
        raise InputError("give only one of --network, --orienteering and --nodes")
    if budget is not None and not (budget == budget and 0 < budget < float("inf")):
        raise ConfigError("--budget", f"must be a finite number > 0, got {budget}")
    if network is not None:
        return load_network(network, budget=budget), default_mission_map()
    if orienteering is not None:
        return load_orienteering(orienteering, budget=budget, endpoints=endpoints), None
    if seed < 0:
        raise ConfigError("--seed", f"must be >= 0, got {seed}")
    map_ = default_mission_map()
    extra = {} if budget is None else {"budget": budget}
    return generate_network(map_, n_nodes=40 if nodes is None else nodes, seed=seed, **extra), map_


@app.command()
def solve(
    solver: Annotated[str, typer.Option("--solver", "-s", help="Registered solver name.")] = "de",
    network: Annotated[
        Path | None, typer.Option("--network", help="Network JSON (from 'mission generate').")
    ] = None,
    orienteering: Annotated[
        Path | None, typer.Option("--orienteering", help="Orienteering instance (Tmax P / x y s).")
    ] = None,
    budget: BudgetOpt = None,
    nodes: NodesOpt = None,
    seed: SeedOpt = 0,
    objective: Annotated[
        str, typer.Option("--objective", help="'orienteering' (max W_R) or 'book' (min C_R).")
    ] = "orienteering",
    endpoints: Annotated[
        str | None,
        typer.Option("--endpoints", help="first-last (Tsiligirides) or first-second (Chao)."),
    ] = None,
    time_limit: Annotated[
        float | None, typer.Option("--time-limit", help="Wall-clock limit, s.")
    ] = None,
    json: Annotated[bool, typer.Option("--json", help="One JSON object on stdout.")] = False,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Draw the route to this image.")
    ] = None,
) -> None:
    """Plan a route with one solver; print its metrics."""
    from armpa_opt.cli.common import print_json
    from armpa_opt.mission import MissionProblem
    from armpa_opt.mission.solvers import REGISTRY

    cls = REGISTRY.get(solver)
    net, map_ = _network(network, orienteering, nodes, seed, budget, endpoints)
    problem = MissionProblem(net, objective=objective)
    result = cls().solve(problem, seed=seed, time_limit=time_limit)
    m = dict(result.metrics)
    row = {
        "solver": result.solver,
        "status": result.status.value,
        "objective": result.objective,
        "sense": result.sense,
        "route": list(result.solution) if result.solution is not None else None,
        "weight": m.get("weight"),
        "tasks": m.get("tasks"),
        "route_time": m.get("route_time"),
        "budget": net.budget,
        "remaining": m.get("remaining"),
        "penalty": m.get("penalty"),
        "cost": m.get("cost"),
        "nodes": m.get("nodes"),
        "bound": result.bound,
        "gap": result.gap,
        "wall_time": result.stats.wall_time,
        "cpu_time": result.stats.cpu_time,
        "iterations": result.stats.iterations,
        "evaluations": result.stats.evaluations,
        "message": result.message,
    }
    if plot is not None:
        from armpa_opt.mission.plot import save_route_plot

        save_route_plot(
            plot, net, result.solution, map_=map_, title=f"{result.solver}: {result.status.value}"
        )
    if json:
        print_json(row)
        return
    _print_table(row)


def _print_table(row: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"mission solver {row['solver']}", show_header=False)
    table.add_column("metric", style="bold")
    table.add_column("value")
    for key, value in row.items():
        if key == "solver":
            continue
        if isinstance(value, float):
            text = "-" if value != value else f"{value:.6g}"
        elif isinstance(value, list):
            text = " ".join(map(str, value))
        else:
            text = "-" if value is None else str(value)
        table.add_row(key, text)
    Console().print(table)


@app.command()
def generate(
    out: Annotated[Path, typer.Option("--out", "-o", help="JSON file to write.")],
    nodes: Annotated[int, typer.Option("--nodes", "-k", help="Number of waypoints.")] = 40,
    seed: SeedOpt = 0,
    budget: BudgetOpt = None,
    keep_land_edges: Annotated[
        bool, typer.Option("--keep-land-edges", help="Keep edges that cross land.")
    ] = False,
) -> None:
    """Draw a seeded operation network on the Whitsunday map and save it as JSON."""
    from armpa_opt.mission import generate_network, save_network

    if seed < 0:
        raise ConfigError("--seed", f"must be >= 0, got {seed}")
    if out.is_dir():
        raise InputError(f"--out {out} is a folder; give a file name")
    extra: dict = {"keep_land_edges": keep_land_edges}
    if budget is not None:
        extra["budget"] = budget
    net = generate_network(n_nodes=nodes, seed=seed, **extra)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_network(net, out)
    typer.echo(f"wrote {out}: {net.n_nodes} nodes, {net.n_edges} edges, {net.n_tasks} tasks")


@app.command("solvers")
def list_solvers(
    json: Annotated[bool, typer.Option("--json", help="One JSON object on stdout.")] = False,
) -> None:
    """List the registered mission solvers and their capabilities."""
    from armpa_opt.cli.common import print_json
    from armpa_opt.mission.solvers import REGISTRY

    rows = {
        name: {
            "exact": cls.exact,
            "stochastic": cls.stochastic,
            "objectives": list(cls.objectives),
            "doc": (cls.__doc__ or "").strip().splitlines()[0],
        }
        for name in REGISTRY
        for cls in [REGISTRY.get(name)]
    }
    if json:
        print_json(rows)
        return
    for name, r in rows.items():
        kind = "exact" if r["exact"] else "heuristic"
        typer.echo(f"{name:15s} {kind:9s} {','.join(r['objectives']):20s} {r['doc']}")
