"""Drawing an operation network and a route on the map (like the book's Figs 5.1, 7.8)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from armpa_opt.mission.network import OperationNetwork


def plot_route(
    network: OperationNetwork,
    route: Sequence[int] | None = None,
    *,
    map_: Any = None,
    ax: Any = None,
    title: str | None = None,
) -> Any:
    """Draw the map (if given), every edge, the task edges and the route.

    Args:
        network: The network.
        route: Node ids of the route to highlight, or ``None``.
        map_: A ``GridMap`` drawn underneath (water blue, shallow light, land brown).
        ax: Matplotlib axes to draw on (a new figure if ``None``).
        title: Axes title.

    Returns:
        The axes.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.colors import ListedColormap

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 7))
    if map_ is not None:
        cmap = ListedColormap(["#8c6d46", "#9ecae1", "#2b6ca3"])
        v = np.asarray(map_.values)
        classes = np.where(v <= 0, 0, np.where(v < 0.9, 1, 2))
        ax.imshow(
            classes,
            origin="lower",
            extent=map_.extent,
            cmap=cmap,
            vmin=0,
            vmax=2,
            interpolation="nearest",
        )
    xy = network.positions[:, :2]
    segs = xy[network.edges]
    plain = ~network.has_task
    ax.add_collection(
        LineCollection(segs[plain], colors="0.75", linewidths=0.8, zorder=2, label="edge")
    )
    if network.has_task.any():
        ax.add_collection(
            LineCollection(
                segs[network.has_task],
                colors="#f0a500",
                linewidths=2.0,
                zorder=3,
                label="task edge",
            )
        )
    scored = network.scores > 0
    ax.scatter(xy[~scored, 0], xy[~scored, 1], s=12, c="k", zorder=4)
    if scored.any():
        ax.scatter(
            xy[scored, 0],
            xy[scored, 1],
            s=10 + 4 * network.scores[scored],
            c="#f0a500",
            edgecolors="k",
            zorder=4,
            label="scored node",
        )
    if route is not None and len(route) > 1:
        r = np.asarray(route)
        ax.plot(xy[r, 0], xy[r, 1], "-", color="#d62728", lw=2.5, zorder=5, label="route")
    s, d = network.start, network.end
    ax.scatter(*xy[s], marker="s", s=90, c="#2ca02c", edgecolors="k", zorder=6, label="start")
    ax.scatter(*xy[d], marker="*", s=180, c="#d62728", edgecolors="k", zorder=6, label="end")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="best", fontsize=8, framealpha=0.9)
    if title:
        ax.set_title(title)
    return ax


def save_route_plot(
    path: str | Path,
    network: OperationNetwork,
    route: Sequence[int] | None = None,
    *,
    map_: Any = None,
    title: str | None = None,
) -> Path:
    """Draw with :func:`plot_route` and write the figure to ``path`` (PNG, SVG, ...)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 7))
    plot_route(network, route, map_=map_, ax=ax, title=title)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return p
