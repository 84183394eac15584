"""Time-optimal arrival over a fine grid: the global reference of a leg (SPEC 6.3).

The set of points the vehicle can reach from the leg's start by time ``t`` is the
zero sub-level set of a function ``φ(x, t)`` that obeys the Hamilton–Jacobi
equation ``φ_t + H(x, t, ∇φ) = 0`` (the level-set reachability front of Lolla,
Lermusiaux et al., exact for strong and dynamic flows up to discretisation). The
first time the front passes a grid node is that node's optimal arrival time; the
time-optimal path to the goal is traced back from it along the front's normal,
the vehicle at each instant making good the ground velocity that pushes the front
out fastest there (:func:`backtrack`).

Why a level set: the current changes in time (the book's vortex snapshots, ocean
models' hourly fields), which breaks the static fast-marching and ordered-upwind
schemes; a time-dependent graph search is exact only on its lattice of headings
and so does not converge under grid refinement; the level set converges (first
order where the front has corners, higher where it is smooth) and is the field's
standard for dynamic flows. The march is compiled (:mod:`._reachkernel`) and only
updates the block the front has reached plus a band.

What the front honours and what it relaxes (so its time is a lower bound on any
feasible path's, up to discretisation):

* honoured — the water speed ``|υ|`` (never exceeded; slower is allowed); the
  sway limit of the crab model, as the ground directions it forbids where the
  current is stronger than ``sway_max``: there the allowed directions form two
  disjoint cones (about the current and against it), and the front keeps one level
  set per cone, merged only where the current is below the limit, so it never
  combines the two (a zigzag through a forbidden heading); land and the known
  obstacles grown by their margins, at the time the front passes them (buoyant
  obstacles move and every boundary grows); the leg's window;
* relaxed — the depth: the front moves in the horizontal plane with, at every
  point and time, the best of the currents at the depths the field distinguishes
  within the depth band (the path's own depth changes cost nothing), and an
  obstacle blocks only where it blocks at every depth of the band; the yaw-rate
  limit (turns are instant, and within one cone a zigzag is allowed, though never
  faster than the straight heading it averages) and the pitch limit; the vertical
  current; the crab model's ground-speed floor.

The polished path of :class:`armpa_opt.motion.solvers.reference.Reachability`
honours everything, like every solver's path.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from armpa_opt.core.errors import ConfigError
from armpa_opt.motion import _reachkernel as RK
from armpa_opt.motion.problem import LegProblem
from armpa_opt.world.current import CurrentField, TimeVariation

BAND_CELLS = 8
"""Half-width of the band updated about the front, in ``φ`` units of cells (``|φ| < 8h``)."""

BAND_DILATE = 6
"""Cells the band is widened by, so the nodes just outside it keep moving towards it."""

BAND_EVERY = 3
"""Steps between rebuilds of the band (the front moves at most half a cell a step)."""

INIT_CELLS = 3.0
"""Radius of the start disc, in cells, set from the locally uniform current's closed form."""

CURRENT_KNOT = 30.0
"""Seconds between evaluations of a continuously varying current (linear in between)."""

PROBE_DEPTHS = 11
"""Depths probed over the band to decide whether a field depends on depth."""

DIST_CAP = 24
"""Cells beyond which the distance to the blocked set is not measured (``_FrontGrid.distance``)."""

GOAL_PATCH = 2
"""Nodes each side of the goal that must be reached before the march stops (backtracking)."""


@dataclass(frozen=True, eq=False)
class Front:
    """The arrival-time field of one leg and the goal's time.

    Attributes:
        x: Node abscissae ``(nx,)``, metres.
        y: Node ordinates ``(ny,)``.
        arrival: First arrival time per node ``(ny, nx)``, absolute seconds (``inf``
            where the front never came before the march stopped, and on blocked nodes).
        goal_time: Arrival time at the goal (absolute, ``inf`` if not reached).
        t0: The leg's start time.
        resolution: Node spacing ``h``, metres.
        depths: Depths whose currents the front took the best of.
        steps: Time steps marched.
        reason: Why the goal was not reached (empty when it was).
        blocked: Nodes blocked at the leg's start ``(ny, nx)`` (land, obstacles).
        cones: The level sets marched: ``(0,)`` where the sway limit never binds,
            else ``(1, -1)``: ground directions about ``+ĉ`` and about ``−ĉ``.
        by_cone: The arrival times of each (``arrival`` is their minimum).
    """

    x: np.ndarray
    y: np.ndarray
    arrival: np.ndarray
    goal_time: float
    t0: float
    resolution: float
    depths: np.ndarray
    steps: int
    reason: str = ""
    blocked: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    cones: tuple[int, ...] = (0,)
    by_cone: tuple[np.ndarray, ...] = field(default=(), repr=False)

    @property
    def reached(self) -> bool:
        """Whether the front reached the goal."""
        return math.isfinite(self.goal_time)

    @property
    def duration(self) -> float:
        """The goal's arrival time from the leg's start (s; ``inf`` if not reached)."""
        return self.goal_time - self.t0

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return self.arrival.shape  # type: ignore[return-value]


# ---------------------------------------------------------------- the leg on a grid
def _nodes(problem: LegProblem, h: float) -> tuple[np.ndarray, np.ndarray]:
    xmin, xmax, ymin, ymax = problem.bounds
    nx = int(math.floor((xmax - xmin) / h + 1e-9)) + 1
    ny = int(math.floor((ymax - ymin) / h + 1e-9)) + 1
    if nx < 8 or ny < 8:
        raise ConfigError("resolution", f"{h:g} m leaves fewer than 8 nodes across the leg "
                          f"window ({xmax - xmin:.0f} x {ymax - ymin:.0f} m); use a finer one")
    return xmin + h * np.arange(nx), ymin + h * np.arange(ny)


def _known_depth_nodes(current: CurrentField) -> np.ndarray | None:
    """Depths between which a field is linear in depth (None: not known)."""
    from armpa_opt.world.current import ForecastCurrent, VortexCurrent

    if isinstance(current, ForecastCurrent):
        return _known_depth_nodes(current.base)
    if isinstance(current, VortexCurrent):
        return np.asarray(current.depths, dtype=float)
    z = getattr(current, "z", None)  # a gridded ocean-model field's depth axis
    return None if z is None else np.asarray(z, dtype=float).reshape(-1)


def candidate_depths(problem: LegProblem) -> np.ndarray:
    """The depths whose currents the front takes the best of.

    One depth (the leg's mean) where the field does not depend on depth over the
    band; else the band's ends and every depth of the field's own vertical grid
    inside the band (between them a layered field is linear in depth, so the best
    current lies at one of them), or eleven evenly spaced depths and the leg's end
    depths for a field that does not say.
    """
    v = problem.vehicle
    z_leg = 0.5 * (problem.start[2] + problem.goal[2])
    xmin, xmax, ymin, ymax = problem.bounds
    gx, gy = np.meshgrid(np.linspace(xmin, xmax, 7), np.linspace(ymin, ymax, 7))
    zs = np.linspace(v.depth_min, v.depth_max, PROBE_DEPTHS)
    pts = np.stack([np.broadcast_to(gx[None], (len(zs), 7, 7)),
                    np.broadcast_to(gy[None], (len(zs), 7, 7)),
                    np.broadcast_to(zs[:, None, None], (len(zs), 7, 7))], -1)
    c = problem.current.sample(pts, problem.t0)[..., :2]
    if float(np.abs(c - c[:1]).max()) <= 1e-12 * max(1.0, float(np.abs(c).max())):
        return np.array([z_leg])
    known = _known_depth_nodes(problem.current)
    band = [v.depth_min, v.depth_max]
    if known is None:
        nodes = np.r_[zs, band, problem.start[2], problem.goal[2]]
    else:
        nodes = np.r_[known[(known > v.depth_min) & (known < v.depth_max)], band]
    return np.unique(np.round(nodes, 9))


class _FrontGrid:
    """The leg on the grid: node coordinates, currents and the blocked set over time."""

    def __init__(self, problem: LegProblem, h: float):
        self.problem = problem
        self.h = h
        self.x, self.y = _nodes(problem, h)
        self.gx, self.gy = np.meshgrid(self.x, self.y)
        self.depths = candidate_depths(problem)
        self.shape = self.gx.shape
        n = self.gx.size
        self._pts = np.empty((len(self.depths), n, 3))
        self._pts[..., 0] = self.gx.reshape(-1)
        self._pts[..., 1] = self.gy.reshape(-1)
        self._pts[..., 2] = self.depths[:, None]
        coast = (problem.grid.clearance_at(np.stack([self.gx, self.gy], -1))
                 - problem.coast_margin) if problem.grid is not None else \
            np.full(self.shape, np.inf)
        self.coast = np.ascontiguousarray(coast, dtype=float)
        obs = problem.obstacles
        self.moving = any(len(o.times) > 1 or o.growth > 0 for o in obs)
        self._obs_depth = [self._far_depth(float(np.asarray(o.centre_at(problem.t0))[2]))
                           for o in obs]
        self._knots: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def _far_depth(self, zc: float) -> float:
        v = self.problem.vehicle
        return max(abs(zc - v.depth_min), abs(v.depth_max - zc))

    def distance(self, t: float) -> np.ndarray:
        """Signed distance (m) to the blocked set at time ``t``, capped at ``DIST_CAP`` cells.

        Positive where free. The cap is harmless: the constraint ``φ ≥ −d`` only acts
        near blocked nodes or deep inside the reached set, where ``φ`` no longer
        matters; it lets each obstacle be measured on its own box only.
        """
        p = self.problem
        d = self.coast.copy()
        cap = DIST_CAP * self.h
        np.minimum(d, cap, out=d)
        x0, y0, h = self.x[0], self.y[0], self.h
        ny, nx = self.shape
        for o, dz in zip(p.obstacles, self._obs_depth, strict=True):
            r = float(o.radius_at(t)) + p.obstacle_margin
            if dz >= r:  # the vehicle may pass over or under it within the depth band
                continue
            reach = math.sqrt(r * r - dz * dz)  # its section at the band's farthest depth
            c = np.asarray(o.centre_at(t), dtype=float)
            span = reach + cap
            i0 = max(int(math.floor((c[0] - span - x0) / h)), 0)
            i1 = min(int(math.ceil((c[0] + span - x0) / h)) + 1, nx)
            j0 = max(int(math.floor((c[1] - span - y0) / h)), 0)
            j1 = min(int(math.ceil((c[1] + span - y0) / h)) + 1, ny)
            if i0 >= i1 or j0 >= j1:
                continue
            sub = d[j0:j1, i0:i1]
            np.minimum(sub, np.hypot(self.gx[j0:j1, i0:i1] - c[0],
                                     self.gy[j0:j1, i0:i1] - c[1]) - reach, out=sub)
        return d

    def _evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        c = self.problem.current.sample(self._pts, t)
        nz = len(self.depths)
        cx = np.ascontiguousarray(c[..., 0].reshape(nz, *self.shape))
        cy = np.ascontiguousarray(c[..., 1].reshape(nz, *self.shape))
        return cx, cy

    def current(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Horizontal current ``(cx, cy)``, each ``(nz, ny, nx)``, in force at ``t``."""
        cur = self.problem.current
        kind = cur.time_variation
        if kind is TimeVariation.STEADY:
            key = 0.0
        elif kind is TimeVariation.PIECEWISE:
            key = float(cur.snapshot_start(int(cur.snapshot_index(t))))
            t = max(t, key)
        else:  # continuous: linear between evaluations every CURRENT_KNOT seconds
            k0 = math.floor(t / CURRENT_KNOT)
            a, b = self._knot(k0 * CURRENT_KNOT), self._knot((k0 + 1) * CURRENT_KNOT)
            w = t / CURRENT_KNOT - k0
            return ((1.0 - w) * a[0] + w * b[0], (1.0 - w) * a[1] + w * b[1])
        return self._knot(key, t)

    def _knot(self, key: float, t: float | None = None):
        got = self._knots.get(key)
        if got is None:
            if len(self._knots) > 4:
                self._knots.pop(min(self._knots))
            got = self._knots[key] = self._evaluate(key if t is None else t)
        return got

    def free(self, cx: np.ndarray, cy: np.ndarray, sway: float) -> np.ndarray:
        """Nodes where the current at some candidate depth is below the sway limit."""
        return np.ascontiguousarray((np.hypot(cx, cy) <= sway).any(axis=0), np.uint8)

    def next_change(self, t: float) -> float:
        """The next time the current in force changes after ``t`` (``inf``: never)."""
        cur = self.problem.current
        if cur.time_variation is not TimeVariation.PIECEWISE:
            return math.inf
        k = int(cur.snapshot_index(t))
        if k >= cur.n_snapshots - 1:
            return math.inf
        return float(cur.snapshot_start(k + 1))


# ---------------------------------------------------------------- the march
START_DIRECTIONS = 720
"""Normal directions over which the start's reachable set is computed (its gauge)."""


def _start_disc(leg: _FrontGrid, t0: float, sway: float, cone: int = 0
                ) -> tuple[np.ndarray, np.ndarray, float]:
    """``φ`` and arrival times after a short time ``τ`` (``INIT_CELLS`` cells of travel).

    Over so short a time the current is that at the start, and the set reachable
    after ``τ`` is ``start + τ·K`` with ``K`` the convex hull of the ground velocities
    (sway-limited where the current is strong); a node ``d`` from the start is first
    reached at the gauge ``T(d) = max_p (p·d) / H(p)`` over normal directions ``p``.
    ``φ = |υ|·(T − τ)`` then has the exact set as its zero level.
    """
    p = leg.problem
    speed = p.speed
    s = p.start
    c = p.current.sample(np.array([[s[0], s[1], d] for d in leg.depths]), t0)[:, :2]
    ang = np.linspace(0.0, 2.0 * np.pi, START_DIRECTIONS, endpoint=False)
    normals = np.column_stack([np.cos(ang), np.sin(ang)])
    support = np.array([max(RK.support(float(ck[0]), float(ck[1]), float(n[0]), float(n[1]),
                                       speed, sway, cone)[0] for ck in c) for n in normals])
    tau = INIT_CELLS * leg.h / speed
    dx, dy = leg.gx - s[0], leg.gy - s[1]
    reach = support > 1e-12 * speed
    proj = (dx[..., None] * normals[reach, 0] + dy[..., None] * normals[reach, 1])
    gauge = np.max(proj / support[reach], axis=-1)
    if not reach.all():  # a direction the front cannot advance in at all: never there
        back = np.max(dx[..., None] * normals[~reach, 0] + dy[..., None] * normals[~reach, 1],
                      axis=-1)
        gauge = np.where(back > 1e-9, np.inf, gauge)
    gauge = np.maximum(gauge, 0.0)
    phi = speed * (np.minimum(gauge, 1e6) - tau)
    arrival = np.where(phi <= 0.0, t0 + gauge, np.inf)
    return np.ascontiguousarray(phi), arrival, t0 + tau


def _bilinear(field: np.ndarray, x0: float, y0: float, h: float, xy: np.ndarray) -> float:
    """Bilinear value at ``xy`` of a node field (first node ``(x0, y0)``, spacing ``h``).

    Beyond the outermost nodes the edge values are held.
    """
    fx = (xy[0] - x0) / h
    fy = (xy[1] - y0) / h
    ny, nx = field.shape
    i = min(max(int(math.floor(fx)), 0), nx - 2)
    j = min(max(int(math.floor(fy)), 0), ny - 2)
    tx, ty = min(max(fx - i, 0.0), 1.0), min(max(fy - j, 0.0), 1.0)
    return float(field[j, i] * (1 - tx) * (1 - ty) + field[j, i + 1] * tx * (1 - ty)
                 + field[j + 1, i] * (1 - tx) * ty + field[j + 1, i + 1] * tx * ty)


def _goal_patch(leg: _FrontGrid, goal: np.ndarray) -> tuple[slice, slice]:
    i = int(math.floor((goal[0] - leg.x[0]) / leg.h))
    j = int(math.floor((goal[1] - leg.y[0]) / leg.h))
    ny, nx = leg.shape
    return (slice(max(j - GOAL_PATCH + 1, 0), min(j + GOAL_PATCH + 1, ny)),
            slice(max(i - GOAL_PATCH + 1, 0), min(i + GOAL_PATCH + 1, nx)))


def _connected(leg: _FrontGrid, free: np.ndarray) -> bool:
    """Whether start and goal lie in one component of the free nodes (8-connected)."""
    labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
    p = leg.problem

    def label_near(pt: np.ndarray) -> set[int]:
        i = int(round((pt[0] - leg.x[0]) / leg.h))
        j = int(round((pt[1] - leg.y[0]) / leg.h))
        block = labels[max(j - 1, 0):j + 2, max(i - 1, 0):i + 2]
        return set(int(v) for v in block.reshape(-1) if v > 0)

    return bool(label_near(p.start) & label_near(p.goal))


class FrontTimeout(Exception):
    """The deadline passed while the front was marching (carries how far it came)."""


def arrival_front(problem: LegProblem, resolution: float, *, cfl: float = 0.5,
                  horizon: float | None = None, deadline: float = math.inf) -> Front:
    """March the reachability front of ``problem`` on a grid of ``resolution`` metres.

    Args:
        problem: The leg (crab kinematics).
        resolution: Node spacing ``h``, metres.
        cfl: Courant number of the time step (``dt = cfl·h / max(α_x + α_y)``).
        horizon: Longest leg time marched, seconds (default: eight straight
            still-water times).
        deadline: ``time.perf_counter()`` value after which the march gives up.

    Returns:
        The :class:`Front`; ``reason`` says why the goal was not reached, if it was not.

    Raises:
        FrontTimeout: ``deadline`` passed before the march ended.
    """
    _check_front_settings(problem, resolution, cfl)
    leg = _FrontGrid(problem, float(resolution))
    h, t0 = leg.h, problem.t0
    speed = problem.speed
    sway = float(problem.vehicle.sway_max)
    sway = sway if math.isfinite(sway) else 1e300
    t_end = t0 + (horizon if horizon is not None else 8.0 * problem.distance / speed)
    dist = np.ascontiguousarray(leg.distance(t0))
    blocked0 = dist < 0.0

    def done(reason: str, arrival: np.ndarray, steps: int) -> Front:
        return Front(leg.x, leg.y, arrival, math.inf, t0, h, leg.depths, steps, reason,
                     blocked0)

    if not _connected(leg, ~blocked0):
        return done("the goal is enclosed: no water connects it to the start inside the leg "
                    "window, with land and the known obstacles grown by their margins",
                    np.full(leg.shape, np.inf), 0)
    cones, phis, arrivals, t = _initial_fronts(leg, t0, sway, dist, blocked0)
    k1, k2, nxt = (np.empty_like(phis[0]) for _ in range(3))
    goal = problem.goal
    rows, cols = _goal_patch(leg, goal)

    def at_goal() -> float:
        return min(_bilinear(ph, leg.x[0], leg.y[0], h, goal) for ph in phis)

    def first(arrs: list[np.ndarray]) -> np.ndarray:
        return arrs[0] if len(arrs) == 1 else np.minimum(arrs[0], arrs[1])

    g_prev = at_goal()
    goal_time, steps, last_new, stop_at = math.inf, 0, t, math.inf
    active = np.ones(leg.shape, dtype=np.uint8)
    bounds = (0, 1, 0, 1)
    while t < min(t_end, stop_at):
        if time.perf_counter() > deadline:
            raise FrontTimeout(f"{t - t0:.0f} s of leg time marched in {steps} steps")
        dt, cx, cy = _time_step(leg, t, cfl)
        if leg.moving:
            dist = np.ascontiguousarray(leg.distance(t + dt))
        if steps % BAND_EVERY == 0:
            band = _narrow_band(phis, h)
            if band is None:
                return done("the front vanished (the reachable set left the leg window)",
                            first(arrivals), steps)
            active, bounds = band
        new = 0
        for k, cone in enumerate(cones):
            RK.rk3_step(phis[k], cx, cy, dist, speed, sway, cone, h, dt, *bounds, active,
                        k1, k2, nxt)
            new += RK.record(phis[k], nxt, t, dt, arrivals[k])
            phis[k], nxt = nxt, phis[k]
        if len(cones) == 2:
            # where the current is below the sway limit the vehicle may change cone
            RK.couple(phis[0], phis[1], leg.free(cx, cy, sway))
        steps += 1
        if new:
            last_new = t
        g = at_goal()
        if goal_time == math.inf and g <= 0.0 < g_prev:
            goal_time = t + dt * g_prev / (g_prev - g)
            stop_at = goal_time + 4.0 * h / speed
        g_prev = g
        t += dt
        if goal_time < math.inf and np.isfinite(first(arrivals)[rows, cols]).all():
            break
        if not leg.moving and t - last_new > 20.0 * h / speed and goal_time == math.inf:
            return done("the front stopped before the goal: the current is stronger than "
                        "the vehicle across every way there", first(arrivals), steps)
    if goal_time == math.inf:
        return done(f"the goal was not reached within {t_end - t0:.0f} s of the leg's start "
                    "(the current or moving obstacles bar every way there)", first(arrivals),
                    steps)
    return Front(leg.x, leg.y, first(arrivals), goal_time, t0, h, leg.depths, steps, "",
                 blocked0, cones, tuple(arrivals))


def _initial_fronts(leg: _FrontGrid, t0: float, sway: float, dist: np.ndarray,
                    blocked: np.ndarray) -> tuple[tuple[int, ...], list, list, float]:
    """``(cones, φ per cone, arrival times per cone, t)`` of the start disc.

    Two heading cones (either side of the current) where the sway limit may bind,
    one otherwise; φ is held outside the blocked set and its nodes never arrive.
    """
    cones = (1, -1) if _sway_binds(leg, sway) else (0,)
    phis, arrivals, t = [], [], t0
    for cone in cones:
        phi_c, arr_c, t = _start_disc(leg, t0, sway, cone)
        np.maximum(phi_c, -dist, out=phi_c)
        arr_c[blocked] = np.inf
        phis.append(phi_c)
        arrivals.append(arr_c)
    return cones, phis, arrivals, t


def _check_front_settings(problem: LegProblem, resolution: float, cfl: float) -> None:
    """Refuse a leg or grid the front cannot march (naming the setting)."""
    if problem.kinematics != "crab":
        raise ConfigError("kinematics", "the reachability front models the crab kinematics "
                          f"(the physical one), not {problem.kinematics!r}")
    if not (math.isfinite(resolution) and resolution > 0):
        raise ConfigError("resolution", f"must be a positive number of metres, got {resolution}")
    if not 0.0 < cfl <= 0.9:
        raise ConfigError("cfl", f"must lie in (0, 0.9], got {cfl}")


def _time_step(leg: _FrontGrid, t: float, cfl: float) -> tuple[float, np.ndarray, np.ndarray]:
    """``(dt, cx, cy)``: a CFL step from ``t`` and the current it is marched in.

    The step ends at the next snapshot change at the latest; in a continuous field
    the current is read at its middle.
    """
    speed = leg.problem.speed
    cx, cy = leg.current(t)
    alpha = float(np.max(speed + np.abs(cx)) + np.max(speed + np.abs(cy)))
    dt = cfl * leg.h / alpha
    change = leg.next_change(t)
    if t + dt > change:
        dt = max(change - t, 1e-9)
    if leg.problem.current.time_variation is TimeVariation.CONTINUOUS:
        cx, cy = leg.current(t + 0.5 * dt)
    return dt, cx, cy


def _narrow_band(phis: list[np.ndarray], h: float
                 ) -> tuple[np.ndarray, tuple[int, int, int, int]] | None:
    """``(active, bounds)`` of the narrow band, or None if no front is left.

    The band holds the nodes within ``BAND_CELLS·h`` of a zero level (in φ), widened by
    ``BAND_DILATE``: deep inside nothing moves the front any more, far outside is
    downstream of it.
    """
    band = np.zeros(phis[0].shape, dtype=bool)
    for ph in phis:
        band |= np.abs(ph) < BAND_CELLS * h
    active = ndimage.maximum_filter(band.view(np.uint8), size=2 * BAND_DILATE + 1)
    rr = np.nonzero(active.any(axis=1))[0]
    cc = np.nonzero(active.any(axis=0))[0]
    if len(rr) == 0:
        return None
    return active, (rr[0], rr[-1] + 1, cc[0], cc[-1] + 1)


def _sway_binds(leg: _FrontGrid, sway: float) -> bool:
    """Whether the sway limit may forbid headings anywhere on the leg (then two cones)."""
    if sway >= 1e299:
        return False
    cx, cy = leg.current(leg.problem.t0)
    if leg.problem.current.time_variation is not TimeVariation.STEADY:
        return True
    return bool(np.max(np.hypot(cx, cy)) > sway)


# ---------------------------------------------------------------- the optimal path
def _gradient(arrival: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """∇T at the nodes: central differences, one-sided next to unreached nodes."""
    a = arrival
    fin = np.isfinite(a)
    out = []
    for axis in (1, 0):
        with np.errstate(invalid="ignore"):  # inf - inf next to unreached nodes
            fwd = np.roll(a, -1, axis) - a
            bwd = a - np.roll(a, 1, axis)
        fwd_ok = np.roll(fin, -1, axis) & fin
        bwd_ok = np.roll(fin, 1, axis) & fin
        n = a.shape[axis]
        edge = [slice(None)] * 2
        edge[axis] = n - 1
        fwd_ok[tuple(edge)] = False
        edge[axis] = 0
        bwd_ok[tuple(edge)] = False
        with np.errstate(invalid="ignore"):
            g = np.where(fwd_ok & bwd_ok, 0.5 * (fwd + bwd),
                         np.where(fwd_ok, fwd, np.where(bwd_ok, bwd, 0.0))) / h
        out.append(np.where(np.isfinite(g), g, 0.0))
    return out[0], out[1]


SWAY_SLACK = 0.9
"""Fraction of the sway limit the traced path keeps to (room for the spline that fits it)."""


def backtrack(problem: LegProblem, front: Front, *, sway_slack: float = SWAY_SLACK
              ) -> tuple[np.ndarray, np.ndarray]:
    """The time-optimal path of the front, traced back from the goal.

    Along the optimal path the vehicle is on the front at every instant and makes
    good the ground velocity that maximises ``v·∇T`` there (the maximiser of the
    front's Hamiltonian). The path is integrated backwards in time from the goal by
    Heun's method until it is within half a cell of the start. Where the sway limit
    binds, the path keeps to one cone of directions (that of the earlier arrival,
    changed only where the current is below the limit), and to ``sway_slack`` of the
    limit, so that a spline following it stays inside the limit.

    Returns:
        ``(points, times)``: the path from start to goal ``(k, 3)`` (depth linear in
        arc length between the leg's end depths) and its times ``(k,)``.

    Raises:
        ConfigError: The front did not reach the goal.
    """
    if not front.reached:
        raise ConfigError("front", f"the goal was not reached: {front.reason}")
    leg_h = front.resolution
    fields = front.by_cone or (front.arrival,)
    grads = [_gradient(a, leg_h) for a in fields]
    speed = problem.speed
    limit_sway = float(problem.vehicle.sway_max)
    sway = limit_sway * sway_slack
    sway = sway if math.isfinite(sway) else 1e300
    depths = front.depths
    x0, y0 = front.x[0], front.y[0]
    finite = [np.where(np.isfinite(a), a, 1e30) for a in fields]  # unreached: last

    def interp(f: np.ndarray, p: np.ndarray) -> float:
        return _bilinear(f, x0, y0, leg_h, p)

    def currents(p: np.ndarray, t: float) -> np.ndarray:
        pts = np.column_stack([np.full(len(depths), p[0]), np.full(len(depths), p[1]),
                               depths])
        return problem.current.sample(pts, t)

    def velocity(p: np.ndarray, t: float, k: int) -> np.ndarray:
        c = currents(p, t)
        gx, gy = grads[k]
        px, py = interp(gx, p), interp(gy, p)
        best, v = -math.inf, np.zeros(2)
        for d in range(len(depths)):
            hk, vx, vy = RK.support(float(c[d, 0]), float(c[d, 1]), px, py, speed, sway,
                                    front.cones[k])
            if hk > best:
                best, v = hk, np.array([vx, vy])
        return v

    def cone_at(p: np.ndarray, t: float, k: int) -> int:
        """The cone to trace back in: the earlier arrival, changing only where one may."""
        if len(fields) == 1:
            return 0
        c = currents(p, t)
        if k >= 0 and not bool((np.hypot(c[:, 0], c[:, 1]) <= limit_sway).any()):
            return k
        return int(np.argmin([interp(a, p) for a in finite]))

    start, goal = problem.start[:2], problem.goal[:2]
    p, t = goal.astype(float).copy(), front.goal_time
    k = cone_at(p, t, -1)
    pts, times = [p.copy()], [t]
    dt = 0.5 * leg_h / speed
    limit = int(8 * front.duration / dt) + 100
    for _ in range(limit):
        if np.hypot(*(p - start)) <= 0.5 * leg_h or t - dt <= problem.t0:
            break
        k = cone_at(p, t, k)
        v1 = velocity(p, t, k)
        q = p - dt * v1
        v2 = velocity(q, t - dt, k)
        p = p - 0.5 * dt * (v1 + v2)
        t = t - dt
        pts.append(p.copy())
        times.append(t)
    pts.append(start.astype(float))
    times.append(problem.t0)
    xy = np.array(pts[::-1])
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
    frac = s / s[-1] if s[-1] > 0 else np.linspace(0, 1, len(s))
    z = problem.start[2] + frac * (problem.goal[2] - problem.start[2])
    return np.column_stack([xy, z]), np.array(times[::-1])


# ---------------------------------------------------------------- convergence
@dataclass(frozen=True)
class Convergence:
    """The front's goal time at several resolutions and its extrapolated limit.

    Attributes:
        resolutions: Node spacings, coarse to fine (m).
        times: Goal arrival times from the leg's start at each (s).
        order: Observed order of convergence (``nan`` if the differences do not shrink).
        limit: Richardson-extrapolated time (the finest time where no order is observed).
    """

    resolutions: tuple[float, ...]
    times: tuple[float, ...]
    order: float
    limit: float


def converge(problem: LegProblem, resolutions: tuple[float, float, float] = (40.0, 20.0, 10.0),
             **options) -> Convergence:
    """Goal times at three resolutions halving (or any fixed ratio) and the extrapolated limit.

    With times ``T1, T2, T3`` at ``h, h/r, h/r²`` the observed order is
    ``p = log((T1 − T2)/(T2 − T3)) / log r`` and the limit ``T3 + (T3 − T2)/(r^p − 1)``.
    """
    if len(resolutions) != 3:
        raise ConfigError("resolutions", "give three resolutions, coarse to fine")
    h1, h2, h3 = (float(v) for v in resolutions)
    r = h1 / h2
    if not (h1 > h2 > h3 > 0) or not math.isclose(h2 / h3, r, rel_tol=1e-6):
        raise ConfigError("resolutions", "need three decreasing resolutions with a fixed ratio")
    times = tuple(arrival_front(problem, h, **options).duration for h in (h1, h2, h3))
    t1, t2, t3 = times
    d12, d23 = t1 - t2, t2 - t3
    if all(math.isfinite(v) for v in times) and d12 * d23 > 0 and abs(d23) < abs(d12):
        order = math.log(d12 / d23) / math.log(r)
        limit = t3 - d23 / (r ** order - 1.0)
    else:
        order, limit = math.nan, t3
    return Convergence((h1, h2, h3), times, order, limit)
