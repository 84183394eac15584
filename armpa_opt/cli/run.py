"""``armpa run``: the closed-loop ARMPA mission (the toolkit's main job)."""

from __future__ import annotations

from pathlib import Path

import typer

from armpa_opt.cli.common import err_console, print_json


def run(
    config: Path | None = typer.Option(
        None, "--config", help="ARMPA TOML (e.g. formulations/armpa_ch7.toml); default: built-in"
    ),
    mission_solver: str | None = typer.Option(None, help="Mission solver registry name"),
    motion_solver: str | None = typer.Option(None, help="Motion solver registry name"),
    seed: int | None = typer.Option(None, help="Root seed (default: the config's)"),
    out: Path = typer.Option(Path("armpa-out"), help="Output folder for table, figure, JSON"),
    concurrent: bool | None = typer.Option(
        None, "--concurrent/--sequential", help="Plan the next leg while flying the current one"
    ),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object on stdout"),
    plot: bool = typer.Option(True, "--plot/--no-plot", help="Write the Fig 7.8 picture"),
    three_d: bool = typer.Option(False, "--3d", help="Add a 3-D view to the figure"),
) -> None:
    """Run the book's chapter-7 mission: mission and motion planning in closed loop."""
    from rich.console import Console

    from armpa_opt.synchron.config import build_mission, read_config
    from armpa_opt.synchron.report import markdown_table, plot_mission, rich_table

    cfg = read_config(config)
    if concurrent is not None:
        cfg = cfg.model_copy(
            update={"loop": cfg.loop.model_copy(update={"concurrent": concurrent})}
        )
    world, network, harness = build_mission(
        cfg,
        seed=seed,
        mission_solver=mission_solver,
        motion_solver=motion_solver,
        base_dir=config.parent if config else None,
    )
    out.mkdir(parents=True, exist_ok=True)
    console = err_console if json_out else Console()
    run_seed = cfg.seed if seed is None else seed
    console.print(
        f"[bold]ARMPA[/]: {network.n_nodes} waypoints, {network.n_tasks} tasks, "
        f"T_nabla = {network.budget:.0f} s, mission [cyan]{harness.mission_name}[/] x motion "
        f"[cyan]{harness.motion_name}[/], seed {run_seed}",
        highlight=False,
    )
    with console.status("planning ...") as status:

        def progress(ev) -> None:
            status.update(f"t = {ev.time:7.0f} s  {ev.kind.value} at waypoint {ev.node}")

        result = harness.run(seed=run_seed, on_event=progress)
    result.save_json(out / "mission.json")
    (out / "table_7_1.md").write_text(markdown_table(result) + "\n")
    if plot:
        plot_mission(result, world, network, out / "mission.png", three_d=three_d)
    if json_out:
        summary = result.summary()
        summary["events"] = [e.to_dict() for e in result.events]
        summary["output"] = str(out)
        print_json(summary)
    else:
        console.print(rich_table(result))
        console.print(
            f"weight {result.weight:.1f}, tasks {result.tasks}, remaining "
            f"{result.remaining:.0f} s, collisions {result.collisions}, CPU mission "
            f"{result.cpu_mission:.1f} s / motion {result.cpu_motion:.1f} s",
            highlight=False,
        )
        console.print(
            f"wrote {out / 'mission.json'}, {out / 'table_7_1.md'}"
            + (f", {out / 'mission.png'}" if plot else ""),
            highlight=False,
        )
    if not result.success:
        raise typer.Exit(1)
