"""Figures of planned legs: paths over map, current and obstacles (Figs 6.7–6.9, 6.12).

Matplotlib is imported inside the functions and figures are plain
:class:`matplotlib.figure.Figure` objects written with ``fig.savefig``, so no
backend is chosen here and figures can be written without a display.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from armpa_opt.motion.metrics import PlannedPath, profiles
from armpa_opt.motion.problem import LegProblem

PATH_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown",
                "tab:pink", "tab:olive", "tab:cyan")
MAP_COLOURS = ("#7a5230", "#9ec9e8", "#f2f7fb")


def _paths(results: Mapping[str, Any]) -> dict[str, PlannedPath]:
    out = {}
    for name, r in results.items():
        p = r if isinstance(r, PlannedPath) else getattr(r, "solution", None)
        if isinstance(p, PlannedPath):
            out[name] = p
    return out


def draw_plan(ax: Any, problem: LegProblem, results: Mapping[str, Any], *,
              t: float | None = None, arrows: int = 18, grid: Any = None) -> Any:
    """Draw the window's map classes, the current, obstacle boundaries and the paths.

    Args:
        ax: Matplotlib axes.
        problem: The leg problem.
        results: Name → :class:`SolveResult` or :class:`PlannedPath`.
        t: Time of the current slice and obstacle positions (default: leg start).
        arrows: Quiver arrows per axis.
        grid: Map to draw (default: the problem's window).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    from armpa_opt.world.plot import (
        OBSTACLE_COLOURS,
        draw_endpoints,
        draw_map,
        endpoint_handles,
        label_axes_km,
        map_handles,
        obstacle_handles,
    )

    t = problem.t0 if t is None else t
    km = 1e-3
    xmin, xmax, ymin, ymax = problem.bounds
    g = problem.grid if grid is None else grid
    handles: list[Any] = []
    if g is not None:
        draw_map(ax, g)
        handles += map_handles(g)
    z = 0.5 * (problem.start[2] + problem.goal[2])
    qx, qy = np.meshgrid(np.linspace(xmin, xmax, arrows), np.linspace(ymin, ymax, arrows))
    vel = problem.current.velocity(np.stack([qx, qy, np.full_like(qx, z)], -1), t)
    sp = np.hypot(vel[..., 0], vel[..., 1])
    if sp.max() > 0:
        q = ax.quiver(qx * km, qy * km, vel[..., 0], vel[..., 1], sp, cmap="viridis",
                      width=0.0025, scale=sp.max() * arrows * 1.2)
        ax.figure.colorbar(q, ax=ax, shrink=0.7, label=f"current speed at t = {t:.0f} s (m/s)")
    paths = _paths(results)
    t_end = max([p.times[-1] for p in paths.values()], default=t)
    kinds = set()
    for o in problem.obstacles:
        c = o.centre_at(t)
        colour = OBSTACLE_COLOURS.get(o.kind, "black")
        kinds.add(o.kind)
        ax.add_patch(Circle((c[0] * km, c[1] * km), float(o.radius_at(t)) * km, fill=False,
                            ec=colour, lw=1.2))
        if o.kind == "buoyant" and t_end > t:
            tr = o.centre_at(np.linspace(t, t_end, 60))
            ax.plot(tr[:, 0] * km, tr[:, 1] * km, color=colour, lw=0.8, ls=":")
    for i, (name, p) in enumerate(paths.items()):
        col = PATH_COLOURS[i % len(PATH_COLOURS)]
        ax.plot(p.points[:, 0] * km, p.points[:, 1] * km, color=col, lw=1.8)
        handles.append(Line2D([], [], color=col, lw=1.8, label=f"{name} ({p.duration:.0f} s)"))
        # obstacle boundaries where each obstacle is when the path passes it
        for o in problem.obstacles:
            d = np.linalg.norm(p.points - o.centre_at(p.times), axis=1)
            k = int(np.argmin(d))
            c = o.centre_at(p.times[k])
            ax.add_patch(Circle((c[0] * km, c[1] * km), float(o.radius_at(p.times[k])) * km,
                                fill=False, ec=col, lw=0.7, ls="--"))
    draw_endpoints(ax, problem.start, problem.goal)
    handles += endpoint_handles()
    grown = "grown boundary as the path passes (dashed)" if paths else ""
    handles += obstacle_handles(kinds, grown=grown, drift=bool(paths))
    ax.set_xlim(xmin * km, xmax * km)
    ax.set_ylim(ymin * km, ymax * km)
    label_axes_km(ax)
    ax.legend(handles=handles, fontsize=7, loc="best", framealpha=0.85)
    return ax


def save_leg_figure(problem: LegProblem, results: Mapping[str, Any], path: str, *,
                    three_d: bool = False, profiles_panel: bool = True, grid: Any = None,
                    title: str | None = None) -> None:
    """Write a figure: plan view, optional 3-D view, and surge/sway/yaw-rate profiles."""
    from matplotlib.figure import Figure

    n_cols = 1 + int(three_d) + int(profiles_panel)
    fig = Figure(figsize=(6.5 * n_cols, 6.0), layout="constrained")
    panels = np.atleast_1d(fig.subfigures(1, n_cols))
    ax = panels[0].add_subplot()
    draw_plan(ax, problem, results, grid=grid)
    ax.set_title(title or f"{problem.name}: paths over map, current and obstacles", fontsize=10)
    paths = _paths(results)
    if three_d:
        ax3 = panels[1].add_subplot(projection="3d")
        for i, (name, p) in enumerate(paths.items()):
            ax3.plot(p.points[:, 0] * 1e-3, p.points[:, 1] * 1e-3, p.points[:, 2],
                     color=PATH_COLOURS[i % len(PATH_COLOURS)], label=name)
        ax3.invert_zaxis()
        ax3.set_xlabel("x (km)")
        ax3.set_ylabel("y (km)")
        ax3.set_zlabel("depth (m)")
    if profiles_panel and paths:
        axes = panels[-1].subplots(3, 1, sharex=True)
        for i, (name, p) in enumerate(paths.items()):
            pr = profiles(problem, p)
            c = PATH_COLOURS[i % len(PATH_COLOURS)]
            axes[0].plot(pr["s"], pr["surge"], color=c, lw=1, label=name)
            axes[1].plot(pr["s"], pr["sway"], color=c, lw=1)
            axes[2].plot(pr["s"][1:], np.degrees(pr["yaw_rate"]), color=c, lw=1)
        v = problem.vehicle
        axes[0].axhline(v.u_max, color="r", ls="--", label="vehicle limit")
        for sgn in (-1, 1):
            axes[1].axhline(sgn * v.sway_max, color="r", ls="--")
            axes[2].axhline(sgn * np.degrees(v.yaw_rate_max), color="r", ls="--")
        axes[0].set_ylabel("surge (m/s)")
        axes[1].set_ylabel("sway (m/s)")
        axes[2].set_ylabel("yaw rate (°/s)")
        axes[2].set_xlabel("arc length (m)")
        axes[0].legend(fontsize=7)
    fig.savefig(path, dpi=110)
