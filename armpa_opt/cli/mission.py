"""``armpa mission``: generate operation networks and plan routes on them (book ch. 5)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from armpa_opt.cli.common import (
    JsonOpt,
    SolverSeedOpt,
    TimeLimitOpt,
    check_seconds,
    choice_enum,
    command_group,
    make_solver,
    print_json,
    solver_settings,
    value_of,
)
from armpa_opt.core.catalog import catalog
from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.rng import check_seed

app = command_group("Mission planning on operation networks (book ch. 5).")

MissionSolverName = choice_enum("MissionSolverName", sorted(catalog("mission")))
Objective = choice_enum("Objective", ["orienteering", "book"])
Endpoints = choice_enum("Endpoints", ["first-last", "first-second"])

NodesOpt = Annotated[
    int | None, typer.Option("--nodes", "-k", help="Generate a network of K waypoints.")
]
NetworkSeedOpt = Annotated[
    int, typer.Option("--network-seed", help="Seed of a generated network (its instance).")
]
BudgetOpt = Annotated[
    float | None, typer.Option("--budget", help="Available time T_nabla in s (overrides).")
]
SolverOpt = Annotated[MissionSolverName, typer.Option("--solver", "-s", help="Mission solver.")]
NetworkOpt = Annotated[
    Path | None,
    typer.Option("--network", help="Network JSON (from 'mission generate'), or an "
                 "OPLib/TSPLIB orienteering file (.oplib, .tsp: a depot tour)."),
]
OrienteeringOpt = Annotated[
    str | None,
    typer.Option("--orienteering",
                 help="Orienteering instance: a built-in name (tsiligirides_1, "
                      "chao_diamond_64, ..., or a bundled OPLib instance such as "
                      "kroA150-gen3) or a file (Tmax P / x y score)."),
]
ObjectiveOpt = Annotated[
    Objective, typer.Option("--objective", help="orienteering: max W_R; book: min C_R (5-5).")
]
EndpointsOpt = Annotated[
    Endpoints | None,
    typer.Option("--endpoints", help="Start/end points of an orienteering instance "
                 "(Tsiligirides: first-last, Chao: first-second)."),
]
ConfigOpt = Annotated[Path | None, typer.Option("--config", help="TOML file of solver settings.")]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", help="Solver setting KEY=VALUE (TOML value); repeatable."),
]
PlotOpt = Annotated[Path | None, typer.Option("--plot", help="Draw the route to this image file.")]


def _network(
    network: Path | None,
    orienteering: str | None,
    nodes: int | None,
    network_seed: int,
    budget: float | None,
    endpoints: str | None,
):
    """The network the user asked for, and the map it lives on (or ``None``)."""
    from armpa_opt._api import generate_network, load_network
    from armpa_opt.mission.generate import default_mission_map
    from armpa_opt.mission.tsplib import SUFFIXES

    given = [o for o in (network, orienteering, nodes) if o is not None]
    if len(given) > 1:
        raise InputError("give only one of --network, --orienteering and --nodes")
    check_seconds(budget, "--budget")
    if network is not None:
        if not network.is_file():
            raise InputError(f"--network {network}: "
                             + ("is a folder; give a network file" if network.is_dir()
                                else "file does not exist"))
        net = load_network(network, budget=budget, option="--network")
        # TSPLIB coordinates are not on a map
        return net, None if network.suffix.lower() in SUFFIXES else default_mission_map()
    if orienteering is not None:
        return load_network(orienteering, budget=budget, endpoints=endpoints,
                            option="--orienteering"), None
    check_seed(network_seed, "--network-seed")
    map_ = default_mission_map()
    extra = {} if budget is None else {"budget": budget}
    n = 40 if nodes is None else nodes
    return generate_network(n, seed=network_seed, map_=map_, **extra), map_


def _instance_id(network: Path | None, orienteering: str | None, nodes: int | None,
                 network_seed: int) -> str:
    if network is not None:
        return f"file:{network.name}"
    if orienteering is not None:
        return f"orienteering:{Path(orienteering).stem}"
    return f"generated:k={40 if nodes is None else nodes},seed={network_seed}"


@app.command()
def solve(
    solver: SolverOpt = "de",  # type: ignore[assignment]
    network: NetworkOpt = None,
    orienteering: OrienteeringOpt = None,
    budget: BudgetOpt = None,
    nodes: NodesOpt = None,
    network_seed: NetworkSeedOpt = 0,
    seed: SolverSeedOpt = 0,
    objective: ObjectiveOpt = "orienteering",  # type: ignore[assignment]
    endpoints: EndpointsOpt = None,
    time_limit: TimeLimitOpt = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
    json: JsonOpt = False,
    plot: PlotOpt = None,
) -> None:
    """Plan a route with one solver and report its metrics."""
    from armpa_opt._api import solve_mission
    from armpa_opt.cli.common import check_out_path
    from armpa_opt.core.result import solve_row
    from armpa_opt.mission.solvers import REGISTRY

    cls = REGISTRY.get(value_of(solver))
    settings = solver_settings(config, sets)
    instance = make_solver(cls, settings)
    check_seed(seed, "--seed")
    check_seconds(time_limit, "--time-limit")
    if plot is not None:
        check_out_path(plot, "--plot")
    net, map_ = _network(network, orienteering, nodes, network_seed, budget,
                         value_of(endpoints))
    result = solve_mission(net, instance, objective=value_of(objective), seed=seed,
                           time_limit=time_limit)
    row = solve_row(
        result,
        layer="mission",
        instance=_instance_id(network, orienteering, nodes, network_seed),
        seed=seed,
        settings=instance.config,
        problem={"objective": value_of(objective), "budget": net.budget},
    )
    row["route"] = list(result.solution) if result.solution is not None else None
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
    skip = {"solver", "settings", "settings_hash", "version", "layer"}
    for key, value in row.items():
        if key in skip:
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
    network_seed: NetworkSeedOpt = 0,
    budget: BudgetOpt = None,
    keep_land_edges: Annotated[
        bool, typer.Option("--keep-land-edges", help="Keep edges that cross land.")
    ] = False,
    json: JsonOpt = False,
) -> None:
    """Draw a seeded operation network on the Whitsunday map and save it as JSON."""
    from armpa_opt._api import generate_network
    from armpa_opt.cli.common import check_out_path
    from armpa_opt.mission import save_network

    check_seed(network_seed, "--network-seed")
    check_seconds(budget, "--budget")
    check_out_path(out)
    extra: dict = {"keep_land_edges": keep_land_edges}
    if budget is not None:
        extra["budget"] = budget
    net = generate_network(nodes, seed=network_seed, **extra)
    save_network(net, out)
    facts = {"out": str(out), "nodes": net.n_nodes, "edges": net.n_edges, "tasks": net.n_tasks,
             "start": net.start, "end": net.end, "budget": net.budget}
    if json:
        print_json(facts)
        return
    typer.echo(f"wrote {out}: {net.n_nodes} nodes, {net.n_edges} edges, {net.n_tasks} tasks")


@app.command("corpus")
def corpus(
    out: Annotated[Path, typer.Option("--out", "-o", help="Corpus JSON file to write.")],
    root: Annotated[int, typer.Option("--root", help="Root seed of the networks.")] = 9,
    sizes: Annotated[str, typer.Option("--sizes", help="Comma-separated network sizes.")] = (
        "15,20,25,30,35,40,45,50"),
    time_limit: Annotated[
        float, typer.Option("--time-limit", help="CP-SAT limit per solve, seconds.")] = 60.0,
    map_name: Annotated[
        str, typer.Option("--map", help="Map of the networks: open-water or whitsunday.")
    ] = "open-water",
    endpoints: Annotated[
        str, typer.Option("--endpoints", help="S and D: random (a seeded pair) or farthest.")
    ] = "random",
) -> None:
    """Build a binding-budget corpus: seeded networks with CP-SAT-proven optima."""
    import json as json_text

    from armpa_opt.cli.common import check_out_path
    from armpa_opt.mission.corpus import MAPS, build_corpus

    check_seed(root, "--root")
    if map_name not in MAPS:
        raise ConfigError("--map", f"must be one of {', '.join(MAPS)}, got {map_name!r}")
    if endpoints not in ("random", "farthest"):
        raise ConfigError("--endpoints", f"must be random or farthest, got {endpoints!r}")
    check_seconds(time_limit, "--time-limit")
    try:
        ks = tuple(int(k) for k in sizes.split(","))
    except ValueError:
        raise ConfigError("--sizes", f"expected sizes such as 15,20,25, got {sizes!r}") from None
    if not ks or any(not 3 <= k <= 2000 for k in ks):
        raise ConfigError("--sizes", f"every size must lie in [3, 2000], got {sizes!r}")
    check_out_path(out)
    built = build_corpus(ks, root, time_limit, map_name=map_name, endpoints=endpoints)
    out.write_text(json_text.dumps(built, indent=1) + "\n")
    n = sum(len(e["instances"]) for e in built["networks"])
    typer.echo(f"wrote {n} instances on {len(built['networks'])} networks to {out}")


@app.command("solvers")
def list_solvers(json: JsonOpt = False) -> None:
    """List the registered mission solvers and their capabilities."""
    from armpa_opt.cli.common import solver_table

    solver_table("mission", json)
