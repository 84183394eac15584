"""Pictures of a world: map classes, current arrows, obstacle boundaries (book Figs 6.1, 6.7).

Matplotlib is imported inside the functions and figures are plain
:class:`matplotlib.figure.Figure` objects (written with ``fig.savefig``), so no
backend is chosen here. Plan views are in kilometres; the helpers below are
shared by the mission, motion and Synchron pictures so that all of them use
the same colours, units and legend entries.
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
OBSTACLE_COLOURS = {"static": "black", "buoyant": "crimson"}
"""Edge colours of static and buoyant (drifting) obstacles."""
KM = 1e-3
"""Metres to kilometres: every plan view is drawn in km."""


def new_figure(figsize: tuple[float, float] = (7.5, 7.0), **kwargs: Any) -> Any:
    """A :class:`matplotlib.figure.Figure` that needs neither pyplot nor a backend."""
    from matplotlib.figure import Figure

    kwargs.setdefault("layout", "constrained")
    return Figure(figsize=figsize, **kwargs)


def draw_map(ax: Any, grid: Any, *, zorder: float = 0, max_cells: int = 600) -> None:
    """Draw a map's classes (land, shallow/uncertain, water) with axes in km.

    A map of more than ``max_cells`` cells a side is drawn coarsened by a whole
    factor, each block showing its lowest class (land over shallow over water,
    so that no coast or shallow strip vanishes); a plan view is some 550 pixels
    wide. The classes are coloured here, into a float32 RGBA image, which
    matplotlib resamples as it is; a colour-mapped class array (or an 8-bit
    image) is first converted to float and stacked: 80 MB of peak memory for a
    1000 x 1000 map, against 4 MB for its coarsened RGBA image.
    """
    from matplotlib.colors import to_rgba_array

    classes = classes_of(grid)
    f = -(-max(classes.shape) // max_cells)
    if f > 1:
        h, w = -(-classes.shape[0] // f) * f, -(-classes.shape[1] // f) * f
        padded = np.full((h, w), 2, dtype=classes.dtype)  # water outside the map
        padded[:classes.shape[0], :classes.shape[1]] = classes
        classes = padded.reshape(h // f, f, w // f, f).min(axis=(1, 3))
        xmin, ymin = grid.extent[0], grid.extent[2]
        xmax = xmin + (grid.extent[1] - xmin) * w / grid.values.shape[1]
        ymax = ymin + (grid.extent[3] - ymin) * h / grid.values.shape[0]
    else:
        xmin, xmax, ymin, ymax = grid.extent
    palette = to_rgba_array(MAP_COLOURS).astype(np.float32)
    image = ax.imshow(palette[classes], origin="lower",
                      extent=(xmin * KM, xmax * KM, ymin * KM, ymax * KM),
                      interpolation="nearest", zorder=zorder)
    if f > 1:  # the padding never shows, whatever the axes' limits
        from matplotlib.patches import Rectangle

        x0, x1, y0, y1 = grid.extent
        image.set_clip_path(Rectangle((x0 * KM, y0 * KM), (x1 - x0) * KM, (y1 - y0) * KM,
                                      transform=ax.transData))


def map_handles(grid: Any = None) -> list[Any]:
    """Legend entries of the map classes (only those present in ``grid``, if given)."""
    from matplotlib.patches import Patch

    present = {0, 1} if grid is None else set(np.unique(classes_of(grid)).tolist())
    out = []
    if 0 in present:
        out.append(Patch(fc=MAP_COLOURS[0], label="land / coast"))
    if 1 in present:
        out.append(Patch(fc=MAP_COLOURS[1], ec="0.7", lw=0.5, label="shallow / uncertain"))
    return out


def obstacle_handles(kinds: set[str], *, grown: str = "", drift: bool = False,
                     nominal: bool = False) -> list[Any]:
    """Legend entries of the obstacles drawn (one per kind present).

    Args:
        kinds: Obstacle kinds present (``"static"``, ``"buoyant"``).
        grown: Label of the grown 98 % boundary drawn later on (dashed), if drawn.
        drift: The picture shows drift tracks of buoyant obstacles.
        nominal: The picture fills the nominal radius.
    """
    from matplotlib.lines import Line2D

    out = []
    for kind in ("static", "buoyant"):
        if kind in kinds:
            c = OBSTACLE_COLOURS[kind]
            out.append(Line2D([], [], ls="none", marker="o", ms=10, mfc="none", mec=c,
                              label=f"{kind} obstacle, 98 % boundary"))
    if nominal and kinds:
        out.append(Line2D([], [], ls="none", marker="o", ms=8, mfc="0.4", mec="none",
                          alpha=0.35, label="nominal radius"))
    if grown and kinds:
        out.append(Line2D([], [], ls="none", marker=_dashed_circle(), ms=13, mfc="none",
                          mec="0.3", mew=0.8, label=grown))
    if drift and "buoyant" in kinds:
        out.append(Line2D([], [], color=OBSTACLE_COLOURS["buoyant"], ls=":", lw=1,
                          label="drift track"))
    return out


def _dashed_circle() -> Any:
    """A marker path: a circle drawn as dashes (legend entry of a grown boundary)."""
    from matplotlib.path import Path as MplPath

    verts, codes = [], []
    for a0 in np.linspace(0, 2 * np.pi, 12, endpoint=False):
        arc = np.linspace(a0, a0 + 0.6 * 2 * np.pi / 12, 4)
        verts += list(zip(np.cos(arc), np.sin(arc), strict=True))
        codes += [MplPath.MOVETO] + [MplPath.LINETO] * 3
    return MplPath(verts, codes)


def endpoint_handles(start: str = "start", goal: str = "goal") -> list[Any]:
    """Legend entries of the start (○) and goal (□) markers drawn by :func:`draw_endpoints`."""
    from matplotlib.lines import Line2D

    return [Line2D([], [], ls="none", marker="o", mfc="white", mec="k", ms=8, label=start),
            Line2D([], [], ls="none", marker="s", mfc="white", mec="k", ms=8, label=goal)]


def draw_endpoints(ax: Any, a: Any, b: Any, *, zorder: float = 7) -> None:
    """Start ○ and goal □ markers at points given in metres."""
    ax.plot(a[0] * KM, a[1] * KM, "ko", mfc="white", ms=8, zorder=zorder)
    ax.plot(b[0] * KM, b[1] * KM, "ks", mfc="white", ms=8, zorder=zorder)


def label_axes_km(ax: Any) -> None:
    """Axis labels of a plan view in km, equal aspect."""
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_aspect("equal")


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


def draw_current_land(ax: Any, current: Any, extent: tuple[float, float, float, float],
                      n: int = 300, *, zorder: float = 1) -> bool:
    """Hatch where a gridded current has no water (its NaN cells); True if any.

    The map already shows these cells as land once the current's mask is merged
    into it; the hatching tells the current's land from the coastline's.
    """
    if not current.has_land:
        return False
    xmin, xmax, ymin, ymax = extent
    xs = np.linspace(xmin, xmax, n + 1)
    ys = np.linspace(ymin, ymax, n + 1)
    xc, yc = 0.5 * (xs[1:] + xs[:-1]), 0.5 * (ys[1:] + ys[:-1])
    gx, gy = np.meshgrid(xc, yc)
    land = np.asarray(current.land_at(np.stack([gx, gy], axis=-1)), dtype=bool)
    if not land.any():
        return False
    ax.contourf(xc * KM, yc * KM, land.astype(float), levels=[0.5, 1.5], colors="none",
                hatches=["////"], zorder=zorder)
    ax.contour(xc * KM, yc * KM, land.astype(float), levels=[0.5], colors="0.25",
               linewidths=0.6, zorder=zorder)
    return True


def plot_world(world: World, t: float = 0.0, *, ax: Any = None,
               obstacles: ObstacleSet | None = None, leg: tuple[Any, Any] | None = None,
               depth: float = 0.0, arrows: int = 24, title: str | None = None,
               legend: bool = True, cax: Any = None) -> Any:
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
        legend: Draw the legend (callers that add more to the axes draw their own).
        cax: Axes of the current's colour bar (default: taken from ``ax``'s side).

    Returns:
        The axes drawn on.
    """
    from matplotlib.patches import Circle

    if ax is None:
        ax = new_figure((7.5, 7.0)).add_subplot()
    grid = world.grid
    xmin, xmax, ymin, ymax = grid.extent
    km = KM
    draw_map(ax, grid)

    # current slice: arrows coloured by horizontal speed
    gx, gy = np.meshgrid(np.linspace(xmin, xmax, arrows + 2)[1:-1],
                         np.linspace(ymin, ymax, arrows + 2)[1:-1])
    pts = np.stack([gx, gy, np.full_like(gx, depth)], axis=-1)
    vel = world.current.velocity(pts, t)
    speed = np.hypot(vel[..., 0], vel[..., 1])
    if speed.max() > 0:
        q = ax.quiver(gx * km, gy * km, vel[..., 0], vel[..., 1], speed, cmap="viridis",
                      scale=speed.max() * arrows * 1.1, width=0.0025)
        if cax is None:
            ax.figure.colorbar(q, ax=ax, shrink=0.8, label="current speed (m/s)")
        else:
            ax.figure.colorbar(q, cax=cax, label="current speed (m/s)")

    current_land = draw_current_land(ax, world.current, grid.extent)

    everything = world.obstacles + (obstacles if obstacles is not None else ObstacleSet())
    kinds = set()
    for o in everything:
        c = o.centre_at(t)
        r = float(o.radius_at(t))
        colour = OBSTACLE_COLOURS.get(o.kind, "black")
        kinds.add(o.kind)
        ax.add_patch(Circle((c[0] * km, c[1] * km), r * km, fill=False, lw=1.2, ec=colour))
        ax.add_patch(Circle((c[0] * km, c[1] * km), o.radius * km, fill=True, alpha=0.35,
                            fc=colour, ec="none"))
        if o.kind == "buoyant":
            tr = o.centre_at(np.linspace(o.t0, max(t, o.times[-1]), 60))
            ax.plot(tr[:, 0] * km, tr[:, 1] * km, color=colour, lw=0.8, ls=":")
    handles = map_handles(grid)
    if current_land:
        from matplotlib.patches import Patch

        handles.append(Patch(fc="none", ec="0.25", hatch="////", lw=0.5,
                             label="current's land (NaN cells)"))
    if leg is not None:
        a, b = np.asarray(leg[0]), np.asarray(leg[1])
        ax.plot([a[0] * km, b[0] * km], [a[1] * km, b[1] * km], "k--", lw=1,
                label="straight leg")
        draw_endpoints(ax, a, b)
        handles += endpoint_handles("leg start", "leg goal")
    handles += ax.get_legend_handles_labels()[0]
    handles += obstacle_handles(kinds, drift=True, nominal=True)
    if legend:
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.85)
    ax.set_xlim(xmin * km, xmax * km)
    ax.set_ylim(ymin * km, ymax * km)
    label_axes_km(ax)
    if title is None:
        kind = world.config.current.kind
        if kind == "netcdf":
            from pathlib import Path

            kind = Path(str(world.config.current.path)).name
        title = (f"{world.config.map.source} map, land {grid.land_fraction:.1%}; "
                 f"{kind} current at t = {t:g} s, z = {depth:g} m")
    ax.set_title(title, fontsize=10)
    return ax
