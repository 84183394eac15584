"""Seeded generation of operation networks on a map (book 5.1, SPEC 2.1).

Waypoints are drawn uniformly over the map extent and depth range and rejected
until they lie in open water (5-2). Each node is linked to a Gaussian-random
number of its nearest neighbours; edges whose straight segment crosses land are
dropped (unless asked to keep them); components are then joined through the
shortest water-only links, so the graph is connected but far from complete.
A pool of tasks (5-1) is placed on distinct random edges.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.resources import shipped_default
from armpa_opt.core.rng import as_generator
from armpa_opt.mission.network import (
    OperationNetwork,
    Task,
)


class MapLike(Protocol):
    """What the generator needs from a map (``armpa_opt.world.GridMap`` satisfies it)."""

    @property
    def extent(self) -> tuple[float, float, float, float]: ...  # noqa: D102

    def is_water(self, xy: object) -> np.ndarray: ...  # noqa: D102


def _ch5(key: str):
    """The default of a network setting: ``[network]`` of the shipped ``mission_ch5.toml``."""
    return shipped_default("mission_ch5", "network", key)


@dataclass(frozen=True, kw_only=True)
class NetworkConfig:
    """Settings of :func:`generate_network` (defaults: ``[network]`` of ``mission_ch5.toml``).

    Attributes:
        n_nodes: Number of waypoints k (book: 30-50, up to 150).
        n_tasks: Size of the task pool (5-1), placed on distinct edges.
        neighbours_mean: Mean of the Gaussian number of nearest neighbours per node.
        neighbours_sd: Its standard deviation (the count is rounded and clipped to >= 1).
        depth: ``(min, max)`` depth range of waypoints in metres.
        priority: ``(low, high)`` of rho ~ U.
        risk: ``(low, high)`` of xi ~ U, percent.
        duration: ``(low, high)`` of delta ~ U, seconds.
        keep_land_edges: Keep edges whose segment crosses land.
        sample_spacing: Spacing in metres of the points checked along an edge.
        budget: Available time T_nabla in seconds.
        speed: Vehicle speed |v| in m/s.
        neutral_weight: Weight of edges without a task.
        risk_floor: Smallest risk fraction in the task weight.
        start: Start node id, or ``None`` for one end of the farthest-apart pair.
        end: End node id, or ``None`` for the other end of that pair.
        max_tries: Rejection-sampling attempts per waypoint before giving up.
    """

    n_nodes: int = field(default_factory=_ch5("n_nodes"))
    n_tasks: int = field(default_factory=_ch5("n_tasks"))
    neighbours_mean: float = field(default_factory=_ch5("neighbours_mean"))
    neighbours_sd: float = field(default_factory=_ch5("neighbours_sd"))
    depth: tuple[float, float] = field(default_factory=_ch5("depth"))
    priority: tuple[float, float] = field(default_factory=_ch5("priority"))
    risk: tuple[float, float] = field(default_factory=_ch5("risk"))
    duration: tuple[float, float] = field(default_factory=_ch5("duration"))
    keep_land_edges: bool = field(default_factory=_ch5("keep_land_edges"))
    sample_spacing: float = 5.0
    budget: float = field(default_factory=_ch5("budget"))
    speed: float = field(default_factory=_ch5("speed"))
    neutral_weight: float = field(default_factory=_ch5("neutral_weight"))
    risk_floor: float = field(default_factory=_ch5("risk_floor"))
    start: int | None = None
    end: int | None = None
    max_tries: int = 10_000

    def __post_init__(self) -> None:
        if not isinstance(self.n_nodes, int) or not 3 <= self.n_nodes <= 2000:
            raise ConfigError("n_nodes", f"must be an integer in [3, 2000], got {self.n_nodes!r}")
        if not isinstance(self.n_tasks, int) or self.n_tasks < 0:
            raise ConfigError("n_tasks", f"must be an integer >= 0, got {self.n_tasks!r}")
        if not (self.neighbours_mean >= 1 and self.neighbours_sd >= 0):
            raise ConfigError("neighbours_mean", "needs mean >= 1 and sd >= 0")
        for name, lo, hi in (
            ("depth", 0, math.inf),
            ("priority", 1e-12, math.inf),
            ("risk", 0, 100),
            ("duration", 0, math.inf),
        ):
            a, b = getattr(self, name)
            if not (math.isfinite(a) and math.isfinite(b) and lo <= a <= b <= hi):
                raise ConfigError(name, f"needs {lo} <= low <= high <= {hi}, got ({a}, {b})")
        for name in ("sample_spacing", "budget", "speed", "risk_floor"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(name, f"must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.neutral_weight) and self.neutral_weight >= 0):
            raise ConfigError("neutral_weight", f"must be >= 0, got {self.neutral_weight}")
        for name in ("start", "end"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int) and 0 <= v < self.n_nodes):
                raise ConfigError(name, f"must be a node id in [0, {self.n_nodes - 1}], got {v!r}")
        if self.start is not None and self.start == self.end:
            raise ConfigError("end", "must differ from start")


def generate_network(
    map_: MapLike | None = None,
    *,
    n_nodes: int | None = None,
    seed: int | np.random.Generator | None = None,
    config: NetworkConfig | None = None,
    **overrides: object,
) -> OperationNetwork:
    """Draw a random operation network on a map.

    Args:
        map_: Anything with ``extent`` and ``is_water`` (a ``GridMap``); ``None`` for the
            real Whitsunday map of :func:`armpa_opt.world.default_world`.
        n_nodes: Number of waypoints (overrides ``config.n_nodes``).
        seed: Seed or generator; the same seed gives the same network.
        config: Generation settings.
        **overrides: Fields of :class:`NetworkConfig` to replace.

    Raises:
        InputError: If the map has (almost) no water or the graph cannot be connected.
    """
    cfg = config or NetworkConfig()
    if n_nodes is not None:
        overrides["n_nodes"] = n_nodes
    if overrides:
        from dataclasses import replace

        try:
            cfg = replace(cfg, **overrides)
        except TypeError as exc:
            raise ConfigError("network", str(exc)) from None
    if map_ is None:
        map_ = default_mission_map()
    rng = as_generator(seed)
    pos = _sample_waypoints(map_, cfg.n_nodes, cfg, rng)
    for _ in range(50):
        edges, stuck = _build_edges(map_, pos, cfg, rng)
        if not stuck:
            break
        # a component no water segment can reach: redraw its waypoints
        pos[stuck] = _sample_waypoints(map_, len(stuck), cfg, rng)
    else:
        raise InputError("could not build a connected network in water on this map")
    start, end = cfg.start, cfg.end
    if start is None or end is None:
        s, d = _farthest_pair(pos)
        start = s if start is None else start
        end = (d if d != start else s) if end is None else end
    tasks: list[Task | None] = [None] * len(edges)
    n_tasks = min(cfg.n_tasks, len(edges))
    for i in rng.choice(len(edges), size=n_tasks, replace=False):
        # (5-1) task pool: rho ~ U(1, 10), xi ~ U(0, 100) %, delta ~ U(20, 200) s
        tasks[int(i)] = Task(
            priority=float(rng.uniform(*cfg.priority)),
            risk=float(rng.uniform(*cfg.risk)),
            duration=float(rng.uniform(*cfg.duration)),
        )
    return OperationNetwork(
        pos,
        edges,
        start=int(start),
        end=int(end),
        budget=cfg.budget,
        speed=cfg.speed,
        tasks=tasks,
        neutral_weight=cfg.neutral_weight,
        risk_floor=cfg.risk_floor,
    )


@functools.cache
def default_mission_map() -> MapLike:
    """The real Whitsunday map the book's mission planner uses (10 x 10 km, cached)."""
    from armpa_opt.world import default_world

    return default_world().grid


def segment_in_water(map_: MapLike, a: np.ndarray, b: np.ndarray, spacing: float) -> np.ndarray:
    """Whether the straight x-y segments ``a[i] -> b[i]`` stay in water at every sample.

    Args:
        map_: The map.
        a: Segment starts, ``(n, 2+)``.
        b: Segment ends, ``(n, 2+)``.
        spacing: Distance between samples in metres.
    """
    a, b = np.atleast_2d(a)[:, :2], np.atleast_2d(b)[:, :2]
    if len(a) == 0:
        return np.zeros(0, dtype=bool)
    length = np.linalg.norm(b - a, axis=1)
    n = int(max(2, math.ceil(length.max() / spacing) + 1))
    s = np.linspace(0.0, 1.0, n)
    pts = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
    return np.asarray(map_.is_water(pts)).all(axis=1)


def _sample_waypoints(
    map_: MapLike, n: int, cfg: NetworkConfig, rng: np.random.Generator
) -> np.ndarray:
    """(5-2) p_xy ~ U over the extent, p_z ~ U(depth), rejected until in water."""
    xmin, xmax, ymin, ymax = map_.extent
    out = np.empty((0, 3))
    tries = 0
    while len(out) < n:
        m = max(2 * (n - len(out)), 16)
        cand = np.column_stack(
            [
                rng.uniform(xmin, xmax, m),
                rng.uniform(ymin, ymax, m),
                rng.uniform(cfg.depth[0], cfg.depth[1], m),
            ]
        )
        out = np.vstack([out, cand[np.asarray(map_.is_water(cand[:, :2]), dtype=bool)]])
        tries += m
        if tries > cfg.max_tries * n:
            raise InputError("map: too little open water to place the waypoints")
    return out[:n]


def _nearest(xy: np.ndarray, m: int) -> np.ndarray:
    """Indices of each point's ``m`` nearest points (itself first), nearest first.

    Brute force over all pairs, a block of rows at a time: networks have tens to
    a few thousand waypoints, where this is as fast as a k-d tree and spares
    the planner scipy's import (about 25 MB of a mission's memory).
    """
    k = len(xy)
    m = min(m, k)
    out = np.empty((k, m), dtype=np.int64)
    for lo in range(0, k, 512):
        d = ((xy[lo:lo + 512, None, :] - xy[None, :, :]) ** 2).sum(axis=-1)
        rows = np.arange(d.shape[0])
        d[rows, lo + rows] = -1.0  # the point itself first, whatever its duplicates
        out[lo:lo + d.shape[0]] = np.argsort(d, axis=1, kind="stable")[:, :m]
    return out


def _build_edges(
    map_: MapLike, pos: np.ndarray, cfg: NetworkConfig, rng: np.random.Generator
) -> tuple[list[tuple[int, int]], list[int]]:
    """Nearest-neighbour topology, land-crossing edges dropped, then made connected.

    Returns the edge list and the nodes of a component that could not be joined
    (empty on success).
    """
    k = len(pos)
    xy = pos[:, :2]
    counts = np.clip(np.rint(rng.normal(cfg.neighbours_mean, cfg.neighbours_sd, k)), 1, k - 1)
    idx = _nearest(xy, int(counts.max()) + 1)
    cand = {
        (min(i, int(j)), max(i, int(j)))
        for i in range(k)
        for j in np.atleast_1d(idx[i])[1 : int(counts[i]) + 1]
        if int(j) != i and int(j) < k
    }
    edges = sorted(cand)
    if not cfg.keep_land_edges and edges:
        arr = np.array(edges)
        ok = segment_in_water(map_, xy[arr[:, 0]], xy[arr[:, 1]], cfg.sample_spacing)
        edges = [e for e, keep in zip(edges, ok, strict=True) if keep]
    parent = list(range(k))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for u, v in edges:
        parent[find(u)] = find(v)
    # join components by their shortest water-only links (Kruskal over candidate pairs)
    d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    iu, ju = np.triu_indices(k, 1)
    order = np.argsort(d[iu, ju], kind="stable")
    edge_set = set(edges)
    pending = [(int(iu[o]), int(ju[o])) for o in order]
    batch = 256
    pos_in = 0
    while len({find(i) for i in range(k)}) > 1 and pos_in < len(pending):
        chunk = [p for p in pending[pos_in : pos_in + batch] if find(p[0]) != find(p[1])]
        pos_in += batch
        if not chunk:
            continue
        arr = np.array(chunk)
        ok = (
            np.ones(len(chunk), dtype=bool)
            if cfg.keep_land_edges
            else segment_in_water(map_, xy[arr[:, 0]], xy[arr[:, 1]], cfg.sample_spacing)
        )
        for (u, v), good in zip(chunk, ok, strict=True):
            if good and find(u) != find(v):
                parent[find(u)] = find(v)
                edge_set.add((u, v))
    roots = [find(i) for i in range(k)]
    if len(set(roots)) > 1:
        sizes: dict[int, int] = {}
        for r in roots:
            sizes[r] = sizes.get(r, 0) + 1
        main = max(sizes, key=lambda r: sizes[r])
        return sorted(edge_set), [i for i in range(k) if roots[i] != main]
    return sorted(edge_set), []


def _farthest_pair(pos: np.ndarray) -> tuple[int, int]:
    d = np.linalg.norm(pos[:, None, :2] - pos[None, :, :2], axis=-1)
    i, j = np.unravel_index(int(np.argmax(d)), d.shape)
    return int(min(i, j)), int(max(i, j))
