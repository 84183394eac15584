"""The leg problem of the motion layer (6.2, SPEC 3.1–3.3).

A :class:`LegProblem` bundles everything one path optimisation needs: the
leg's fixed ends and start time, the map window around the leg (or none for
open water), the current field, the obstacles as the planner senses them, the
vehicle's limits, the spline parameterisation and the cost weights. Its
decision vector holds the ``n`` free control points, bounded by the leg's
operating window (not the bare box of the two ends) and the depth range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.motion.cost import evaluate
from armpa_opt.motion.kinematics import MODELS
from armpa_opt.motion.penalty import PenaltyWeights
from armpa_opt.motion.spline import SplineBasis
from armpa_opt.world.current import CurrentField, NoCurrent
from armpa_opt.world.grid import LEG_WINDOW_SIZE, GridMap, leg_window_bounds
from armpa_opt.world.obstacles import ObstacleSet
from armpa_opt.world.vehicle import Vehicle

OBJECTIVES = ("time", "length")
CURRENT_SAMPLING = ("exact", "table")
"""How the compiled cost reads a vortex current (:attr:`LegProblem.current_sampling`)."""
MIN_LEG_LENGTH = 1.0
"""Legs shorter than this (metres) are rejected as zero-length."""


@dataclass(frozen=True, eq=False, kw_only=True)
class LegProblem:
    """One motion-planning problem: a path from ``start`` to ``goal`` from time ``t0``.

    Build it with :func:`make_leg_problem`, which validates the inputs.

    Attributes:
        start: Leg start ``(x, y, z)``, metres (z depth, positive down).
        goal: Leg goal ``(x, y, z)``.
        t0: Time the leg starts, seconds from mission start.
        current: Current field (``velocity(points, t)``).
        grid: Map window around the leg, or ``None`` for open water.
        obstacles: Obstacles as the planner knows them.
        vehicle: Vehicle limits.
        bounds: Operating window ``(xmin, xmax, ymin, ymax)``.
        basis: Spline sampling operator.
        kinematics: ``"crab"`` or ``"book"``.
        objective: ``"time"`` (T_℘) or ``"length"`` (L_℘).
        weights: Penalty weights Φ.
        coast_margin: Required clearance from non-water cells, metres.
        obstacle_margin: Required clearance from obstacle boundaries, metres.
        name: Label (scenario name, leg id).
        current_sampling: How the compiled cost reads a vortex current (or a forecast
            on one): ``"exact"``, the analytic superposition at every midpoint, or
            ``"table"``, a bicubic table of each layer built once per leg window whose
            measured error is below ``1e-5`` of the vehicle speed
            (:mod:`armpa_opt.world._vortextable`; other fields, and the numpy
            reference, are always exact).
    """

    start: np.ndarray
    goal: np.ndarray
    t0: float = 0.0
    current: CurrentField = field(default_factory=NoCurrent)
    grid: GridMap | None = None
    obstacles: ObstacleSet = field(default_factory=ObstacleSet)
    vehicle: Vehicle = field(default_factory=Vehicle)
    bounds: tuple[float, float, float, float]
    basis: SplineBasis = field(default_factory=SplineBasis)
    kinematics: str = "crab"
    objective: str = "time"
    weights: PenaltyWeights = field(default_factory=PenaltyWeights)
    coast_margin: float = 10.0
    obstacle_margin: float = 5.0
    name: str = "leg"
    current_sampling: str = "exact"

    def __post_init__(self) -> None:
        if self.current_sampling not in CURRENT_SAMPLING:
            raise ConfigError("current_sampling", f"must be one of {', '.join(CURRENT_SAMPLING)}, "
                              f"got {self.current_sampling!r}")

    # ------------------------------------------------------------------ derived
    @property
    def n_var(self) -> int:
        """Number of decision variables (``3 n``)."""
        return self.basis.n_var

    @property
    def speed(self) -> float:
        """Water-referenced speed |υ| (m/s)."""
        return float(self.vehicle.speed)

    @property
    def distance(self) -> float:
        """Straight-line distance between the leg ends (m)."""
        return float(np.linalg.norm(self.goal - self.start))

    @property
    def reference(self) -> float:
        """Scale of the objective: still-water straight time (or the distance)."""
        return self.distance / self.speed if self.objective == "time" else self.distance

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds of the decision vector."""
        xmin, _, ymin, _ = self.bounds
        one = np.array([xmin, ymin, self.vehicle.depth_min])
        return np.tile(one, self.basis.n_free)

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds of the decision vector."""
        _, xmax, _, ymax = self.bounds
        one = np.array([xmax, ymax, self.vehicle.depth_max])
        return np.tile(one, self.basis.n_free)

    def straight(self) -> np.ndarray:
        """Decision vector of the straight segment from start to goal."""
        return np.clip(self.basis.straight(self.start, self.goal), self.lower, self.upper)

    def sample(self, X: np.ndarray) -> np.ndarray:
        """Sample points of decision vector(s) ``X`` (see :meth:`SplineBasis.sample`)."""
        return self.basis.sample(X, self.start, self.goal)

    def cost(self, X: np.ndarray) -> np.ndarray:
        """Path cost (6-14) of a population ``(pop, 3n)`` → ``(pop,)``.

        Uses the compiled kernel of :mod:`armpa_opt.motion._fastcost` where it
        applies (numba installed, not switched off, a field it handles, finite
        input); otherwise the numpy code of :func:`armpa_opt.motion.cost.evaluate`,
        which stays the reference (:func:`~armpa_opt.motion.cost.reference_cost`).
        Both give the same values to rounding.
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        from armpa_opt.motion import _fastcost  # numba is loaded by the first cost

        if _fastcost.supported(self) and np.isfinite(X).all():
            return _fastcost.path_costs(self, X)
        return evaluate(self, X).cost

    def replace(self, **changes: Any) -> LegProblem:
        """A copy with some fields changed (e.g. a new start and time for re-planning)."""
        from dataclasses import replace

        return replace(self, **changes)


def _fmt(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:g}" for v in p) + ")"


def _as_point(p: object, name: str) -> np.ndarray:
    try:
        arr = np.asarray(p, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected three numbers x, y, z, got {p!r}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected three finite numbers x, y, z, got {p!r}")
    return arr


def make_leg_problem(
    start: object,
    goal: object,
    *,
    t0: float = 0.0,
    grid: GridMap | None = None,
    current: CurrentField | None = None,
    obstacles: ObstacleSet | None = None,
    vehicle: Vehicle | None = None,
    n_ctrl: int = 5,
    degree: int = 3,
    samples: int = 120,
    kinematics: str = "crab",
    objective: str = "time",
    weights: PenaltyWeights | None = None,
    window_size: float = LEG_WINDOW_SIZE,
    coast_margin: float = 10.0,
    obstacle_margin: float = 5.0,
    check_reachable: bool = True,
    name: str = "leg",
    current_sampling: str = "exact",
) -> LegProblem:
    """Validate a leg and build its :class:`LegProblem`.

    Args:
        start: Leg start ``(x, y, z)``.
        goal: Leg goal ``(x, y, z)``.
        t0: Start time of the leg, seconds.
        grid: Whole map (the leg's window is cut from it) or ``None`` for open water.
        current: Current field (default: still water).
        obstacles: Obstacles as sensed by the planner (default: none).
        vehicle: Vehicle limits (default: REMUS-100).
        n_ctrl: Number of free control points ``n`` (book: 5).
        degree: Spline degree (order ``K = degree + 1``).
        samples: Sample points ``m`` along the path.
        kinematics: ``"crab"`` (default) or ``"book"``.
        objective: ``"time"`` (default) or ``"length"``.
        weights: Penalty weights Φ of (6-14).
        window_size: Side of the square operating window, metres (book: 3500).
        coast_margin: Clearance kept from non-water cells, metres.
        obstacle_margin: Clearance kept from obstacle boundaries, metres.
        check_reachable: Reject legs where the current beats the vehicle everywhere.
        name: Label of the problem.
        current_sampling: ``"exact"`` or ``"table"`` (see :class:`LegProblem`).

    Raises:
        InputError: Start or goal malformed, outside the map, on land, outside the
            depth range; zero-length leg; current stronger than the vehicle over
            the whole window.
        ConfigError: A setting is out of range.
    """
    a, b = _as_point(start, "start"), _as_point(goal, "goal")
    vehicle = vehicle or Vehicle()
    _check_settings(kinematics, objective, t0)
    _check_ends(a, b, vehicle)
    current = current if current is not None else NoCurrent()
    window, bounds = _leg_window(a, b, grid, window_size, current)
    _check_current_covers(current, a, b, bounds, t0, vehicle.speed)
    window = _current_land(current, window, bounds, a, b)
    basis = SplineBasis(n_free=n_ctrl, degree=degree, samples=samples)
    problem = LegProblem(
        start=a,
        goal=b,
        t0=float(t0),
        current=current,
        grid=window,
        obstacles=obstacles if obstacles is not None else ObstacleSet(),
        vehicle=vehicle,
        bounds=tuple(float(v) for v in bounds),  # type: ignore[arg-type]
        basis=basis,
        kinematics=kinematics,
        objective=objective,
        weights=weights or PenaltyWeights(),
        coast_margin=float(coast_margin),
        obstacle_margin=float(obstacle_margin),
        name=name,
        current_sampling=current_sampling,
    )
    if check_reachable:
        _check_reachable(problem)
    return problem


def _check_settings(kinematics: str, objective: str, t0: float) -> None:
    if kinematics not in MODELS:
        raise ConfigError("kinematics", f"must be one of {', '.join(MODELS)}, got {kinematics!r}")
    if objective not in OBJECTIVES:
        raise ConfigError(
            "objective", f"must be one of {', '.join(OBJECTIVES)}, got {objective!r}"
        )
    if not math.isfinite(t0):
        raise ConfigError("t0", "start time must be finite")


def _check_ends(a: np.ndarray, b: np.ndarray, vehicle: Vehicle) -> None:
    if float(np.linalg.norm(b - a)) < MIN_LEG_LENGTH:
        raise InputError(
            f"zero-length leg: start {_fmt(a)} and goal {_fmt(b)} are less than "
            f"{MIN_LEG_LENGTH:g} m apart"
        )
    for p, nm in ((a, "start"), (b, "goal")):
        if not vehicle.depth_min <= p[2] <= vehicle.depth_max:
            raise InputError(
                f"{nm}: depth {p[2]:g} m outside [{vehicle.depth_min:g}, {vehicle.depth_max:g}] m"
            )


def _leg_window(a: np.ndarray, b: np.ndarray, grid: GridMap | None, size: float,
                current: CurrentField | None = None
                ) -> tuple[GridMap | None, tuple[float, float, float, float]]:
    """The leg's map window (or ``None`` in open water) and its bounds (SPEC 3.1).

    A current defined only over its data (a gridded ocean-model field) cuts the window
    to the data's extent as the map does.
    """
    data = current.data_extent if current is not None else None
    if grid is None:
        bounds = leg_window_bounds(a, b, size)
        if data is not None:
            bounds = _intersect(bounds, data)
        return None, bounds
    for p, nm in ((a, "start"), (b, "goal")):
        if not bool(grid.contains(p[:2])):
            raise InputError(
                f"{nm}: ({p[0]:g}, {p[1]:g}) lies outside the map extent {grid.extent}"
            )
        if not bool(grid.is_water(p[:2])):
            raise InputError(
                f"{nm}: ({p[0]:g}, {p[1]:g}) lies on coast or uncertain water "
                f"(cell value {float(grid.value_at(p[:2])):.2f})"
            )
    cut = grid.leg_bounds(a, b, size)
    if data is not None:
        cut = _intersect(cut, data)
    window = grid.window(*cut)
    return window, window.extent


def _intersect(box, other) -> tuple[float, float, float, float]:
    """The overlap of two ``(xmin, xmax, ymin, ymax)`` boxes (empty: a degenerate box)."""
    xmin, xmax = max(box[0], other[0]), min(box[1], other[1])
    ymin, ymax = max(box[2], other[2]), min(box[3], other[3])
    return (xmin, max(xmax, xmin), ymin, max(ymax, ymin))


LEG_TIME_FACTOR = 2.0
"""A leg's time window for coverage checks: from ``t0`` to ``t0 +`` this many straight
still-water times (a current-limited path can take longer; beyond the data the
planners hold its last values, see :meth:`CurrentField.sample`)."""


def _check_current_covers(current: CurrentField, a: np.ndarray, b: np.ndarray, bounds,
                          t0: float, speed: float) -> None:
    """Refuse a leg whose ends, depths or time span lie outside the current's data."""
    if current.data_extent is None:
        return
    ends = (min(a[0], b[0]), max(a[0], b[0]), min(a[1], b[1]), max(a[1], b[1]))
    current.check_covers(bounds=ends, what="leg ends")
    span = LEG_TIME_FACTOR * float(np.linalg.norm(b - a)) / speed
    current.check_covers(depths=(min(a[2], b[2]), max(a[2], b[2])),
                         times=(float(t0), float(t0) + span), what="leg")


LAND_CELL = 10.0
"""Cell side (m) of the land map built from a current's land cells in open water."""


def _current_land(current: CurrentField, window: GridMap | None, bounds, a: np.ndarray,
                  b: np.ndarray) -> GridMap | None:
    """The window with the current's land cells (NaN in the data) as land.

    In open water a map of the data's land is made for the window. Leg ends on the
    data's land are refused.
    """
    if not current.has_land:
        return window
    for p, nm in ((a, "start"), (b, "goal")):
        if bool(np.asarray(current.land_at(p[:2]))):
            raise InputError(
                f"{nm}: ({p[0]:g}, {p[1]:g}) lies on land of the current data (a NaN cell)")
    if window is not None:
        return current.merge_land(window)
    xmin, xmax, ymin, ymax = bounds
    cell = max(LAND_CELL, math.sqrt((xmax - xmin) * (ymax - ymin) / 1e6))
    return current.land_map(bounds, cell)


def _check_reachable(problem: LegProblem, n: int = 25) -> None:
    """Reject a leg whose whole window has current at least as fast as the vehicle.

    A current that beats the vehicle everywhere leaves no path at all, which is
    an input error; a current that is too strong only in places is left to the
    solvers (they report ``INFEASIBLE`` when no feasible path is found).
    """
    xmin, xmax, ymin, ymax = problem.bounds
    gx, gy = np.meshgrid(np.linspace(xmin, xmax, n), np.linspace(ymin, ymax, n))
    zs = {problem.start[2], problem.goal[2], 0.5 * (problem.start[2] + problem.goal[2])}
    pts = np.concatenate(
        [np.stack([gx, gy, np.full_like(gx, z)], -1).reshape(-1, 3) for z in zs]
        + [problem.start[None], problem.goal[None]]
    )
    c = problem.current.sample(pts, problem.t0)
    if float(np.linalg.norm(c, axis=-1).min()) >= problem.speed:
        raise InputError(
            f"goal unreachable: the current is at least as fast as the vehicle "
            f"({problem.speed:g} m/s) everywhere in the leg window at t = {problem.t0:g} s"
        )
