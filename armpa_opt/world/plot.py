"""Pictures of a world: map classes, current arrows, obstacle boundaries (book Figs 6.1, 6.7).

Matplotlib is imported inside the functions; callers choose the backend
(the CLI uses Agg).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armpa_opt.core.rng import as_generator
from armpa_opt.world.imagemap import classes_of
from armpa_opt.world.obstacles import ObstacleSet
from armpa_opt.world.world import World

MAP_COLOURS = ("#7a5230", "#9ec9e8", "#f2f7fb")
"""Colours of coast/land, uncertain/shallow and water."""


def demo_leg(world: World, seed: int | None = 0, min_length: float = 3000.0,
             max_length: float = 6000.0) -> tuple[np.ndarray, np.ndarray]:
    """Two open-water points ``(x, y, z)`` a few km apart, drawn from ``seed``.

    Used to place demonstration obstacles; falls back to the map's diagonal.
    """
    rng = as_generator(seed)
    xmin, xmax, ymin, ymax = world.grid.extent
    lo, hi = np.array([xmin, ymin]), np.array([xmax, ymax])
    for _ in range(2000):
        a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
        d = float(np.linalg.norm(b - a))
        if min_length <= d <= max_length and world.grid.is_water(np.stack([a, b])).all():
            z = rng.uniform(5.0, 30.0)
            return np.array([*a, z]), np.array([*b, z])
    return np.array([*(lo + 0.1 * (hi - lo)), 10.0]), np.array([*(lo + 0.9 * (hi - lo)), 10.0])


def plot_world(world: World, t: float = 0.0, *, ax: Any = None,
               obstacles: ObstacleSet | None = None, leg: tuple[Any, Any] | None = None,
               depth: float = 0.0, arrows: int = 24, title: str | None = None) -> Any:
    """Draw the map, the current at ``depth`` and time ``t``, and obstacle boundaries.

    Args:
        world: The world to draw.
        t: Time of the current snapshot and obstacle positions, seconds.
        ax: Matplotlib axes (a new figure when None).
        obstacles: Obstacles to draw in addition to ``world.obstacles``.
        leg: Optional ``(a, b)`` leg drawn as a dashed line with start ○ and end □.
        depth: Depth of the current slice, metres.
        arrows: Quiver arrows per axis.
        title: Axes title (default: a summary line).

    Returns:
        The axes drawn on.
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Circle

    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 7.0), constrained_layout=True)
    grid = world.grid
    xmin, xmax, ymin, ymax = grid.extent
    km = 1e-3
    ax.imshow(classes_of(grid), origin="lower", cmap=ListedColormap(MAP_COLOURS), vmin=-0.5,
              vmax=2.5, extent=(xmin * km, xmax * km, ymin * km, ymax * km),
              interpolation="nearest")

    # current slice: arrows coloured by horizontal speed
    gx, gy = np.meshgrid(np.linspace(xmin, xmax, arrows + 2)[1:-1],
                         np.linspace(ymin, ymax, arrows + 2)[1:-1])
    pts = np.stack([gx, gy, np.full_like(gx, depth)], axis=-1)
    vel = world.current.velocity(pts, t)
    speed = np.hypot(vel[..., 0], vel[..., 1])
    if speed.max() > 0:
        q = ax.quiver(gx * km, gy * km, vel[..., 0], vel[..., 1], speed, cmap="viridis",
                      scale=speed.max() * arrows * 1.1, width=0.0025)
        plt.colorbar(q, ax=ax, shrink=0.8, label="current speed (m/s)")

    everything = world.obstacles + (obstacles if obstacles is not None else ObstacleSet())
    for o in everything:
        c = o.centre_at(t)
        r = float(o.radius_at(t))
        colour = "black" if o.kind == "static" else "crimson"
        ax.add_patch(Circle((c[0] * km, c[1] * km), r * km, fill=False, lw=1.2, ec=colour))
        ax.add_patch(Circle((c[0] * km, c[1] * km), o.radius * km, fill=True, alpha=0.35,
                            fc=colour, ec="none"))
        if o.kind == "buoyant":
            tr = o.centre_at(np.linspace(o.t0, max(t, o.times[-1]), 60))
            ax.plot(tr[:, 0] * km, tr[:, 1] * km, color=colour, lw=0.8, ls=":")
    if leg is not None:
        a, b = np.asarray(leg[0]), np.asarray(leg[1])
        ax.plot([a[0] * km, b[0] * km], [a[1] * km, b[1] * km], "k--", lw=1)
        ax.plot(a[0] * km, a[1] * km, "ko", mfc="white", ms=8)
        ax.plot(b[0] * km, b[1] * km, "ks", mfc="white", ms=8)
    ax.set_xlim(xmin * km, xmax * km)
    ax.set_ylim(ymin * km, ymax * km)
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_aspect("equal")
    if title is None:
        title = (f"{world.config.map.source} map, land {grid.land_fraction:.1%}; "
                 f"{world.config.current.kind} current at t = {t:g} s, z = {depth:g} m")
    ax.set_title(title, fontsize=10)
    return ax
