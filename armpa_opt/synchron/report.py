"""Table 7.1 of a simulated mission and the Fig 7.8 picture."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from armpa_opt.mission.network import OperationNetwork
from armpa_opt.synchron.result import MissionResult
from armpa_opt.world.world import World


def table_rows(result: MissionResult) -> list[dict[str, Any]]:
    """Rows like the book's Table 7.1: each mission plan, then the resultant route.

    ``cpu_time`` of a plan is its mission planner CPU plus the motion planner CPU
    of the legs flown under it.
    """
    rows = []
    for p in result.plans:
        motion = sum(lg.cpu_time for lg in result.legs if lg.plan == p.index)
        rows.append(
            {
                "mission": _ordinal(p.index),
                "route_time": p.route_time,
                "budget": p.budget,
                "nodes": len(p.route),
                "total_cost": p.total_cost,
                "cpu_time": p.cpu_time + motion,
                "reason": p.reason,
            }
        )
    rows.append(
        {
            "mission": "Resultant route",
            "route_time": result.route_time,
            "budget": result.budget,
            "nodes": result.nodes,
            "total_cost": result.total_cost,
            "cpu_time": result.cpu_mission + result.cpu_motion,
            "reason": "success" if result.success else (result.message or "failure"),
        }
    )
    return rows


def cost_text(total_cost: float, reason: str) -> str:
    """C_nabla as printed: three decimals, or what a missing value means."""
    if total_cost == total_cost and abs(total_cost) != float("inf"):
        return f"{total_cost:.3f}"
    if reason.startswith("fallback"):
        return "– (fallback: no route cost)"
    return "– (no leg flown)"


def _ordinal(i: int) -> str:
    names = ("First", "Second", "Third", "Fourth", "Fifth", "Sixth", "Seventh", "Eighth")
    return names[i] if i < len(names) else f"#{i + 1}"


def markdown_table(result: MissionResult) -> str:
    """Table 7.1 as Markdown."""
    head = "| Mission | T_R (s) | T_nabla (s) | # Nodes | Total C_nabla | CPU time (s) | Why |"
    lines = [head, "|---|---:|---:|---:|---:|---:|---|"]
    for r in table_rows(result):
        lines.append(
            f"| {r['mission']} | {r['route_time']:.0f} | {r['budget']:.0f} | {r['nodes']} | "
            f"{cost_text(r['total_cost'], r['reason'])} | {r['cpu_time']:.1f} | {r['reason']} |"
        )
    return "\n".join(lines)


def rich_table(result: MissionResult) -> Any:
    """Table 7.1 as a rich table for the terminal."""
    from rich.table import Table

    title = (
        f"ARMPA mission ({result.mission_solver} x {result.motion_solver}, seed {result.seed}): "
        + ("success" if result.success else f"FAILED - {result.message}")
    )
    table = Table(title=title)
    for name, justify in (
        ("Mission", "left"),
        ("T_R (s)", "right"),
        ("T_nabla (s)", "right"),
        ("# Nodes", "right"),
        ("Total C_nabla", "right"),
        ("CPU time (s)", "right"),
        ("Why", "left"),
    ):
        table.add_column(name, justify=justify)
    for r in table_rows(result):
        table.add_row(
            r["mission"],
            f"{r['route_time']:.0f}",
            f"{r['budget']:.0f}",
            str(r["nodes"]),
            cost_text(r["total_cost"], r["reason"]),
            f"{r['cpu_time']:.1f}",
            r["reason"],
        )
    return table


ROUTE_COLOURS = ("#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
_KM = 1e-3


def plot_mission(
    result: MissionResult,
    world: World,
    network: OperationNetwork,
    path: str | Path | None = None,
    *,
    three_d: bool = False,
) -> Any:
    """Fig 7.8: map, current, obstacles, mission plans, planned and executed leg paths.

    Obstacles are drawn where they are when their leg starts (thin) and ends (bold:
    the boundary has grown with the uncertainty), with the drift of buoyant ones
    between the two; every mission plan as a dashed route, replaced local paths
    thin, the flown path red with the visit order of its waypoints. Plan views
    are in km.

    Returns the :class:`matplotlib.figure.Figure` (no pyplot, no backend switch);
    saves it as PNG when ``path`` is given.
    """
    from armpa_opt.world.plot import map_handles, new_figure, obstacle_handles, plot_world

    # laid out by hand (in inches, below), so that saving draws the figure once: a layout
    # engine or a tight bounding box draws it twice, about as long as the rest
    fig = new_figure((_PLAN_WIDTH + (_VIEW_3D if three_d else 0.0), 9.0), layout=None)
    ax, cax = fig.add_axes((0.1, 0.1, 0.5, 0.5)), fig.add_axes((0.7, 0.1, 0.05, 0.5))
    plot_world(
        world,
        t=0.0,
        ax=ax,
        cax=cax,
        arrows=18,
        legend=False,
        title=(
            f"ARMPA mission: {len(result.plans)} plan(s), "
            f"{result.motion_replans} motion re-plans, "
            f"T_R = {result.route_time:.0f} / {result.budget:.0f} s"
        ),
    )
    P = network.positions
    handles: list[Any] = map_handles(world.grid)
    handles += _draw_network(ax, P, network.edges)
    handles += _draw_plans(ax, result, P)
    kinds = _draw_legs(ax, result)
    handles += _draw_flown_route(ax, result, P)
    handles += obstacle_handles(kinds, grown="same obstacle at its leg's end (grown)", drift=True)
    handles += _draw_start_and_end(ax, result, P)
    ax3 = fig.add_axes((0.7, 0.1, 0.2, 0.5), projection="3d") if three_d else None
    _lay_out(fig, ax, cax, ax3, legend_rows=-(-len(handles) // _LEGEND_COLUMNS))
    # below the map, so that it hides nothing
    fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 0.0),
               ncol=_LEGEND_COLUMNS, fontsize=7, frameon=False)
    if ax3 is not None:
        _draw_3d(ax3, result, P)
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig


_PLAN_WIDTH, _VIEW_3D, _LEGEND_COLUMNS = 8.5, 4.5, 3
"""Figure width of the plan view and its colour bar, and that added by the 3-D view
(inches); columns of the legend."""


def _lay_out(fig: Any, ax: Any, cax: Any, ax3: Any, *, legend_rows: int) -> None:
    """Place the square plan view, its colour bar, the 3-D view and room for the legend.

    Sizes in inches: a 6-inch plan view with its tick labels and title around it, the
    colour bar to its right, the legend's rows below (so the figure grows with them).
    """
    side, left, top = 6.0, 0.7, 0.4
    bottom = 0.55 + 0.17 * legend_rows + 0.15
    width = fig.get_figwidth()
    height = bottom + side + top
    fig.set_size_inches(width, height)
    ax.set_position((left / width, bottom / height, side / width, side / height))
    cax.set_position(((left + side + 0.25) / width, (bottom + 0.1 * side) / height,
                      0.2 / width, 0.8 * side / height))
    if ax3 is not None:
        ax3.set_position((_PLAN_WIDTH / width, bottom / height, (width - _PLAN_WIDTH - 0.6)
                          / width, side / height))


def _draw_network(ax: Any, P: np.ndarray, edges: Any) -> list[Any]:
    """The operation network's edges and waypoints; their legend entries."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    ends = np.asarray(list(edges), dtype=int).reshape(-1, 2)
    ax.add_collection(LineCollection(P[ends][:, :, :2] * _KM, colors="0.6", linewidths=0.5,
                                     zorder=2))
    ax.scatter(P[:, 0] * _KM, P[:, 1] * _KM, s=10, color="k", zorder=3)
    return [
        Line2D([], [], color="0.6", lw=0.5, label="network edge"),
        Line2D([], [], ls="none", marker="o", ms=3, color="k", label="waypoint"),
    ]


def _draw_plans(ax: Any, result: MissionResult, P: np.ndarray) -> list[Any]:
    """Every mission plan as a dashed route; one legend entry per plan."""
    from matplotlib.lines import Line2D

    handles = []
    for p in result.plans:
        r = np.asarray(p.route)
        c = ROUTE_COLOURS[p.index % len(ROUTE_COLOURS)]
        ax.plot(P[r, 0] * _KM, P[r, 1] * _KM, ls="--", lw=1.2, color=c, zorder=4)
        handles.append(
            Line2D(
                [],
                [],
                ls="--",
                lw=1.2,
                color=c,
                label=f"mission plan {p.index + 1} ({p.reason.split(' (')[0]})",
            )
        )
    return handles


def _draw_legs(ax: Any, result: MissionResult) -> set[str]:
    """Each leg's replaced local paths, its flown path and its obstacles; the kinds drawn.

    Drawn as a few collections rather than an artist per path and circle: the
    same picture, without the per-patch bookkeeping (an ``add_patch`` per circle
    was a third of the figure's build time on the default mission).
    """
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    from armpa_opt.world.plot import OBSTACLE_COLOURS

    replaced = [pp[:, :2] * _KM for lg in result.legs for pp in lg.planned_paths[:-1]]
    flown = [lg.path[:, :2] * _KM for lg in result.legs]
    circles, drifts, drift_colours = [], [], []
    kinds: set[str] = set()
    for lg in result.legs:
        for o in lg.obstacles:
            kinds.add(o["kind"])
            colour = OBSTACLE_COLOURS.get(o["kind"], "black")
            for centre, radius, lw, ls in ((o["centre_start"], o["radius_start"], 0.8, "-"),
                                           (o["centre_end"], o["radius_end"], 1.2, "--")):
                circles.append(Circle((centre[0] * _KM, centre[1] * _KM), radius * _KM,
                                      fill=False, color=colour, lw=lw, ls=ls))
            if o["kind"] == "buoyant":
                drifts.append(np.array([o["centre_start"][:2], o["centre_end"][:2]]) * _KM)
                drift_colours.append(colour)
    if replaced:
        ax.add_collection(LineCollection(replaced, colors="0.2", linewidths=0.6, alpha=0.6,
                                         zorder=5), autolim=False)
    if flown:
        ax.add_collection(LineCollection(flown, colors="red", linewidths=1.8, zorder=6),
                          autolim=False)
    if circles:
        ax.add_collection(PatchCollection(circles, match_original=True, zorder=5),
                          autolim=False)
    if drifts:
        ax.add_collection(LineCollection(drifts, colors=drift_colours, linewidths=0.8,
                                         linestyles=":", zorder=5), autolim=False)
    return kinds


def _draw_flown_route(ax: Any, result: MissionResult, P: np.ndarray) -> list[Any]:
    """The visit order of the flown route's waypoints; legend entries of the leg paths."""
    from matplotlib.lines import Line2D

    from armpa_opt.mission.plot import number_route

    flown = list(result.route)
    number_route(ax, P[:, :2] * _KM, flown, colour="red")
    return [
        Line2D(
            [],
            [],
            color="red",
            lw=1.8,
            label=f"executed path, {max(len(flown) - 2, 0)} waypoints in visit order",
        ),
        Line2D([], [], color="0.2", lw=0.6, label="replaced local paths"),
    ]


def _draw_start_and_end(ax: Any, result: MissionResult, P: np.ndarray) -> list[Any]:
    """The start S (circle) and destination D (square); their legend entries."""
    from matplotlib.lines import Line2D

    s, d = P[result.start], P[result.end]
    ax.plot(s[0] * _KM, s[1] * _KM, "o", ms=9, mfc="white", mec="red", mew=2, zorder=7)
    ax.plot(d[0] * _KM, d[1] * _KM, "s", ms=9, mfc="white", mec="red", mew=2, zorder=7)
    marker = {"ls": "none", "ms": 8, "mfc": "white", "mec": "red", "mew": 2}
    return [
        Line2D([], [], marker="o", label=f"start S ({result.start})", **marker),
        Line2D([], [], marker="s", label=f"destination D ({result.end})", **marker),
    ]


def _draw_3d(ax3: Any, result: MissionResult, P: np.ndarray) -> None:
    """The flown leg paths and the route's waypoints in 3-D (depth downwards)."""
    flown = list(result.route)
    for lg in result.legs:
        ax3.plot(lg.path[:, 0] * _KM, lg.path[:, 1] * _KM, lg.path[:, 2], color="red")
    ax3.scatter(
        P[flown, 0] * _KM,
        P[flown, 1] * _KM,
        P[flown, 2],
        color="k",
        s=12,
    )
    ax3.set_xlabel("x east (km)")
    ax3.set_ylabel("y north (km)")
    ax3.set_zlabel("depth (m)")
    ax3.invert_zaxis()
