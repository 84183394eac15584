"""Drawing an operation network and a route on the map (like the book's Figs 5.1, 7.8).

Figures are :class:`matplotlib.figure.Figure` objects written with
``fig.savefig``: no backend is chosen here. Plan views are in kilometres.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from armpa_opt.mission.network import OperationNetwork

KM = 1e-3
ROUTE_COLOUR = "#d62728"
TASK_COLOUR = "#f0a500"


def number_route(
    ax: Any, xy_km: np.ndarray, route: Sequence[int], *, colour: str = "k", zorder: float = 8
) -> None:
    """Write the visit order 1, 2, ... next to the waypoints between start and end."""
    for order, node in enumerate(list(route)[1:-1], start=1):
        ax.annotate(
            str(order),
            xy_km[node],
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=7,
            color=colour,
            fontweight="bold",
            bbox={
                "boxstyle": "round,pad=0.15",
                "fc": "white",
                "ec": colour,
                "lw": 0.6,
                "alpha": 0.85,
            },
            zorder=zorder,
        )


def plot_route(
    network: OperationNetwork,
    route: Sequence[int] | None = None,
    *,
    map_: Any = None,
    ax: Any = None,
    title: str | None = None,
) -> Any:
    """Draw the map (if given), every edge, the task edges and the route with its visit order.

    Args:
        network: The network.
        route: Node ids of the route to highlight, or ``None``.
        map_: A ``GridMap`` drawn underneath (land brown, shallow light blue, water pale).
        ax: Matplotlib axes to draw on (a new figure if ``None``).
        title: Axes title.

    Returns:
        The axes.
    """
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(7, 7), layout="constrained").add_subplot()
    handles: list[Any] = []
    if map_ is not None:
        from armpa_opt.world.plot import draw_map, map_handles

        draw_map(ax, map_)
        handles += map_handles(map_)
    xy = network.positions[:, :2] * KM
    handles += _draw_edges(ax, network, xy)
    handles += _draw_waypoints(ax, network, xy)
    if route is not None and len(route) > 1:
        handles += _draw_visit_order(ax, route, xy)
    handles += _draw_start_and_end(ax, network, xy)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    # below the map, so that it hides nothing
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.08),
        ncol=3,
        fontsize=7,
        frameon=False,
    )
    if title:
        ax.set_title(title)
    return ax


def _draw_edges(ax: Any, network: OperationNetwork, xy: np.ndarray) -> list[Any]:
    """Every edge, those with a task thick; their legend entries."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    segs = xy[network.edges]
    plain = ~network.has_task
    ax.add_collection(LineCollection(segs[plain], colors="0.6", linewidths=0.8, zorder=2))
    handles = [Line2D([], [], color="0.6", lw=0.8, label="edge")]
    if network.has_task.any():
        ax.add_collection(
            LineCollection(segs[network.has_task], colors=TASK_COLOUR, linewidths=2.0, zorder=3)
        )
        handles.append(Line2D([], [], color=TASK_COLOUR, lw=2.0, label="edge with a task"))
    return handles


def _draw_waypoints(ax: Any, network: OperationNetwork, xy: np.ndarray) -> list[Any]:
    """The waypoints, scored ones sized by their score; their legend entries."""
    from matplotlib.lines import Line2D

    scored = network.scores > 0
    ax.scatter(xy[~scored, 0], xy[~scored, 1], s=12, c="k", zorder=4)
    handles = [Line2D([], [], ls="none", marker="o", ms=4, color="k", label="waypoint")]
    if scored.any():
        ax.scatter(
            xy[scored, 0],
            xy[scored, 1],
            s=10 + 4 * network.scores[scored],
            c=TASK_COLOUR,
            edgecolors="k",
            zorder=4,
        )
        handles.append(
            Line2D(
                [],
                [],
                ls="none",
                marker="o",
                ms=6,
                mfc=TASK_COLOUR,
                mec="k",
                label="scored waypoint (size = score)",
            )
        )
    return handles


def _draw_visit_order(ax: Any, route: Sequence[int], xy: np.ndarray) -> list[Any]:
    """The route with its waypoints numbered in visit order; its legend entry."""
    from matplotlib.lines import Line2D

    r = np.asarray(route)
    ax.plot(xy[r, 0], xy[r, 1], "-", color=ROUTE_COLOUR, lw=2.5, zorder=5)
    number_route(ax, xy, route, colour=ROUTE_COLOUR)
    return [
        Line2D(
            [],
            [],
            color=ROUTE_COLOUR,
            lw=2.5,
            label=f"route, {len(r) - 2} waypoints in visit order 1, 2, ...",
        )
    ]


def _draw_start_and_end(ax: Any, network: OperationNetwork, xy: np.ndarray) -> list[Any]:
    """The start S (circle) and destination D (square); their legend entries."""
    from matplotlib.lines import Line2D

    s, d = network.start, network.end
    ax.scatter(*xy[s], marker="o", s=90, c="white", edgecolors="k", linewidths=1.5, zorder=6)
    ax.scatter(*xy[d], marker="s", s=90, c="white", edgecolors="k", linewidths=1.5, zorder=6)
    return [
        Line2D([], [], ls="none", marker="o", ms=8, mfc="white", mec="k", label=f"start S ({s})"),
        Line2D(
            [], [], ls="none", marker="s", ms=8, mfc="white", mec="k", label=f"destination D ({d})"
        ),
    ]


def save_route_plot(
    path: str | Path,
    network: OperationNetwork,
    route: Sequence[int] | None = None,
    *,
    map_: Any = None,
    title: str | None = None,
) -> Path:
    """Draw with :func:`plot_route` and write the figure to ``path`` (PNG, SVG, ...)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 8), layout="constrained")
    plot_route(network, route, map_=map_, ax=fig.add_subplot(), title=title)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=120, bbox_inches="tight")
    return p
