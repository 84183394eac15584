"""``armpa run``: the closed-loop ARMPA mission (the toolkit's main job)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from armpa_opt.cli.common import (
    CURRENT_HELP,
    JsonOpt,
    ThreeDOpt,
    err_console,
    is_terminal,
    print_json,
    value_of,
)
from armpa_opt.cli.mission import MissionSolverName
from armpa_opt.cli.motion import MotionSolverName


class _Progress:
    """Live display of a running mission: leg k of n, simulated time, re-plans so far."""

    def __init__(self, progress, task) -> None:
        self.progress, self.task = progress, task
        self.route: list[int] = []
        self.leg = 0
        self.mission_replans = self.motion_replans = 0

    def __call__(self, ev) -> None:
        kind = ev.kind.value
        if kind in ("mission_plan", "mission_replan", "fallback"):
            route = ev.detail.get("route")
            if route:
                self.route = list(route)
                self.leg = 0
            self.mission_replans += kind == "mission_replan"
        elif kind == "leg_start":
            self.leg += 1
        elif kind == "motion_replan":
            self.motion_replans += 1
        n = max(len(self.route) - 1, 1)
        self.progress.update(
            self.task,
            total=n,
            completed=min(self.leg, n),
            description=(
                f"leg {self.leg}/{n}  t = {ev.time:7.0f} s  re-plans: mission "
                f"{self.mission_replans}, motion {self.motion_replans}"
            ),
        )


ConfigOpt = Annotated[
    str | None,
    typer.Option("--config", help="ARMPA formulation: a built-in name (armpa_ch7) or a TOML "
                 "file; default: the built-in chapter-7 mission."),
]
MissionOpt = Annotated[
    MissionSolverName | None,
    typer.Option("--mission-solver", help="Mission solver (default: the config's)."),
]
MotionOpt = Annotated[
    MotionSolverName | None,
    typer.Option("--motion-solver", help="Motion solver (default: the config's)."),
]
SeedOpt = Annotated[int | None, typer.Option("--seed", help="Root seed (default: the config's).")]
OutOpt = Annotated[
    Path, typer.Option("--out", "-o", help="Output folder for table, figure and JSON.")
]
ConcurrentOpt = Annotated[
    bool | None,
    typer.Option("--concurrent/--sequential", help="Plan the next leg while flying the "
                 "current one."),
]
CurrentOpt = Annotated[
    str | None,
    typer.Option("--current", help="Replace the world's current (the truth the vehicle "
                 "flies in): " + CURRENT_HELP),
]
ForecastOpt = Annotated[
    str | None,
    typer.Option("--forecast-current", help="A NetCDF forecast the planners plan on while "
                 "the world flies --current (same variable names)."),
]
PlotOpt = Annotated[bool, typer.Option("--plot/--no-plot", help="Write the Fig 7.8 picture.")]


def run(
    config: ConfigOpt = None,
    mission_solver: MissionOpt = None,
    motion_solver: MotionOpt = None,
    seed: SeedOpt = None,
    out: OutOpt = Path("armpa-out"),
    concurrent: ConcurrentOpt = None,
    current: CurrentOpt = None,
    forecast_current: ForecastOpt = None,
    json_out: JsonOpt = False,
    plot: PlotOpt = True,
    three_d: ThreeDOpt = False,
) -> None:
    """Run the book's chapter-7 mission: mission and motion planning in closed loop."""
    from rich.console import Console

    from armpa_opt._api import load_config, prepare_mission
    from armpa_opt.cli.common import check_out_dir
    from armpa_opt.core.resources import formulation_path
    from armpa_opt.core.rng import check_seed
    from armpa_opt.synchron.report import markdown_table

    path = formulation_path(config) if config is not None else None
    check_seed(seed, "--seed", optional=True)
    cfg = _with_currents(load_config(path), current, forecast_current)
    check_out_dir(out)
    from armpa_opt.world.current_text import named_by_options

    with named_by_options(current, forecast_current):
        mission = prepare_mission(
            cfg, seed=seed, mission_solver=value_of(mission_solver),
            motion_solver=value_of(motion_solver), concurrent=concurrent,
            base_dir=path.parent if path else None,
        )
    console = err_console if json_out else Console()
    network, harness = mission.network, mission.harness
    if not json_out:
        console.print(
            f"[bold]ARMPA[/]: {network.n_nodes} waypoints, {network.n_tasks} tasks, "
            f"T_nabla = {network.budget:.0f} s, mission [cyan]{harness.mission_name}[/] x "
            f"motion [cyan]{harness.motion_name}[/], seed {mission.seed}",
            highlight=False,
        )
    result = _run_with_progress(mission, console, live=is_terminal() and not json_out)
    result.save_json(out / "mission.json")
    (out / "table_7_1.md").write_text(markdown_table(result) + "\n")
    if plot:
        mission.plot(result, out / "mission.png", three_d=three_d)
    instance = f"formulation:{path.stem if path else 'armpa_ch7'},seed={mission.seed}"
    _report(result, out, console, json_out, plot, instance=instance, config=mission.config)
    if not result.success:
        raise typer.Exit(1)


def _with_currents(cfg, current: str | None, forecast: str | None):
    """``cfg`` with its world's current replaced (``--current``) and a forecast added."""
    from armpa_opt.world.current_text import current_config, with_forecast

    if current is None and forecast is None:
        return cfg
    cc = current_config(current) if current is not None else cfg.world.current
    if forecast is not None:
        cc = with_forecast(cc, forecast)
    return cfg.model_copy(update={"world": cfg.world.model_copy(update={"current": cc})})


def _run_with_progress(mission, console, *, live: bool):
    """Run the mission, with a live display of its progress on a terminal."""
    if not live:
        return mission.run()
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                  console=console, transient=True) as progress:
        task = progress.add_task("planning the mission ...", total=None)
        return mission.run(on_event=_Progress(progress, task))


def _report(result, out: Path, console, json_out: bool, plot: bool, *, instance: str,
            config) -> None:
    from armpa_opt.synchron.report import rich_table
    from armpa_opt.synchron.result import mission_row

    if json_out:
        row = mission_row(result, instance=instance, config=config)
        row["events"] = [e.to_dict() for e in result.events]
        row["output"] = str(out)
        print_json(row)
        return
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
