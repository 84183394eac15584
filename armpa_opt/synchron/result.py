"""Immutable records of a simulated ARMPA mission."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armpa_opt.core.jsonio import dumps
from armpa_opt.synchron.events import Event


@dataclass(frozen=True)
class PlanRecord:
    """One mission plan (first plan or re-plan) and how it ended.

    Attributes:
        index: 0 for the first plan, then 1, 2, ... for re-plans.
        start: Waypoint the plan starts from.
        start_time: Simulated time the plan was made at.
        budget: Available time T_nabla handed to the mission planner.
        route: Planned node sequence.
        route_time: Planned T_R of the route.
        weight: Planned route weight W_R.
        cost: Mission cost C_R (5-5) of the plan.
        status: Mission solver status.
        cpu_time: Mission planner CPU seconds.
        reason: Why the plan was made ("initial", "late leg i->j", "fallback", ...).
        wait_time: Planning time the mission clock advanced by for this plan (7-2).
        legs_flown: Number of the plan's legs flown before it was replaced or completed.
        total_cost: C_nabla (7-3) of the part of the mission flown under this plan.
    """

    index: int
    start: int
    start_time: float
    budget: float
    route: tuple[int, ...]
    route_time: float
    weight: float
    cost: float
    status: str
    cpu_time: float
    reason: str
    wait_time: float = 0.0
    legs_flown: int = 0
    total_cost: float = float("nan")


@dataclass(frozen=True)
class LegRecord:
    """One leg flown between two waypoints (or attempted: see ``reached``).

    Attributes:
        plan: Index of the mission plan the leg belongs to.
        i: Waypoint left.
        j: Waypoint aimed at (reached unless ``reached`` is false).
        start_time: Simulated time at ``i`` when the leg's path was planned.
        path_time: T_p of the executed path (travel only; for a failed leg the flight
            out and, if made, back to ``i``).
        task_time: Duration of the task on the edge (0 without one).
        expected_time: T_eps = t_ij of the mission model (travel + task).
        weight: Edge weight collected.
        has_task: Whether the edge carries a task.
        motion_replans: In-leg motion re-plans adopted.
        motion_cost: Motion cost C_p (6-14) of the executed path: its flown time plus the
            penalties of its violations in the true current, with the true obstacles.
        collision: Whether the executed path violated map or obstacle clearance (checked
            on a resampling finer than a map cell and the smallest obstacle).
        violations: Violation measures of the executed path by kind.
        cpu_time: Motion planner CPU seconds for the leg (plan and re-plans).
        path: Executed positions ``(m, 3)``.
        path_times: Times at the executed positions ``(m,)``.
        obstacles: Obstacle tracks for drawing: centre at start and end, radius at both.
        wait_time: Planning time the vehicle waited for at ``i`` before departing (7-2),
            0 when planning time is kept out of the mission clock.
        planned_cost: Cost (6-14) of the leg's initial plan as the planner saw it.
        reached: Whether the vehicle reached ``j``.
        failure: Why it did not (empty when it did).
        min_clearance_coast: Smallest distance of the executed path from the coast, m
            (negative: into land by that much).
        min_clearance_obstacles: Smallest distance from the true obstacles' boundaries, m.
    """

    plan: int
    i: int
    j: int
    start_time: float
    path_time: float
    task_time: float
    expected_time: float
    weight: float
    has_task: bool
    motion_replans: int
    motion_cost: float
    collision: bool
    violations: dict[str, float]
    cpu_time: float
    path: np.ndarray = field(repr=False)
    path_times: np.ndarray = field(repr=False)
    planned_paths: tuple[np.ndarray, ...] = field(default=(), repr=False)
    obstacles: tuple[dict[str, Any], ...] = field(default=(), repr=False)
    wait_time: float = 0.0
    planned_cost: float = float("nan")
    reached: bool = True
    failure: str = ""
    min_clearance_coast: float = math.inf
    min_clearance_obstacles: float = math.inf

    @property
    def total_time(self) -> float:
        """Time the leg used: travel plus task."""
        return self.path_time + self.task_time

    @property
    def elapsed(self) -> float:
        """Mission time the leg used: planning wait, travel and task."""
        return self.wait_time + self.path_time + self.task_time

    @property
    def late(self) -> bool:
        """Whether the leg took longer than the mission model expected."""
        return self.total_time > self.expected_time


@dataclass(frozen=True)
class MissionResult:
    """Everything a simulated mission produced."""

    success: bool
    budget: float
    route_time: float
    route: tuple[int, ...]
    start: int
    end: int
    weight: float
    tasks: int
    collisions: int
    mission_solver: str
    motion_solver: str
    seed: int | None
    cpu_mission: float
    cpu_motion: float
    wall_time: float
    total_cost: float
    plans: tuple[PlanRecord, ...]
    legs: tuple[LegRecord, ...]
    events: tuple[Event, ...]
    concurrent: bool = False
    objective: str = "book"
    waiting_time: float = 0.0
    message: str = ""

    @property
    def remaining(self) -> float:
        """T_nabla - T_R (negative when the mission overran)."""
        return self.budget - self.route_time

    @property
    def mission_replans(self) -> int:
        """Mission re-plans after the first plan (fallback included)."""
        return max(len(self.plans) - 1, 0)

    @property
    def motion_replans(self) -> int:
        """In-leg motion re-plans adopted over the mission."""
        return sum(leg.motion_replans for leg in self.legs)

    @property
    def late_legs(self) -> int:
        """Legs that reached their waypoint later than the mission model expected."""
        return sum(leg.late for leg in self.legs if leg.reached)

    @property
    def failed_legs(self) -> int:
        """Legs that did not reach their waypoint."""
        return sum(not leg.reached for leg in self.legs)

    @property
    def fallbacks(self) -> int:
        """Times the loop fell back to the fastest way to D."""
        return sum(p.reason == "fallback" for p in self.plans)

    @property
    def planning_wait(self) -> float:
        """Seconds of planning time counted in the mission clock (7-2)."""
        return sum(p.wait_time for p in self.plans) + sum(lg.wait_time for lg in self.legs)

    @property
    def nodes(self) -> int:
        """Waypoints on the flown route, start and destination included."""
        return len(self.route)

    def summary(self) -> dict[str, Any]:
        """Flat JSON-ready summary (one store row)."""
        return {
            "success": self.success,
            "route_time": self.route_time,
            "budget": self.budget,
            "remaining": self.remaining,
            "route": list(self.route),
            "nodes": self.nodes,
            "tasks": self.tasks,
            "weight": self.weight,
            "mission_replans": self.mission_replans,
            "motion_replans": self.motion_replans,
            "late_legs": self.late_legs,
            "failed_legs": self.failed_legs,
            "fallbacks": self.fallbacks,
            "planning_wait": self.planning_wait,
            "collisions": self.collisions,
            "cpu_mission": self.cpu_mission,
            "cpu_motion": self.cpu_motion,
            "wall_time": self.wall_time,
            "waiting_time": self.waiting_time,
            "total_cost": self.total_cost,
            "mission_solver": self.mission_solver,
            "motion_solver": self.motion_solver,
            "seed": self.seed,
            "concurrent": self.concurrent,
            "objective": self.objective,
            "message": self.message,
        }

    def to_dict(self) -> dict[str, Any]:
        """Full JSON-ready record: summary, plans, legs (with paths) and events."""
        out = self.summary()
        out["plans"] = [asdict(p) for p in self.plans]
        out["legs"] = [_leg_dict(leg) for leg in self.legs]
        out["events"] = [e.to_dict() for e in self.events]
        return out

    def save_json(self, path: str | Path) -> Path:
        """Write :meth:`to_dict` as JSON."""
        path = Path(path)
        path.write_text(dumps(self.to_dict(), indent=1))
        return path


def _leg_dict(leg: LegRecord) -> dict[str, Any]:
    d = {k: v for k, v in asdict(leg).items() if k not in ("path", "path_times", "planned_paths")}
    d["path"] = np.round(leg.path, 2).tolist()
    d["path_times"] = np.round(leg.path_times, 3).tolist()
    d["late"] = leg.late
    return d


def mission_row(result: MissionResult, *, instance: str, config: Any = None) -> dict[str, Any]:
    """The flat row of one closed-loop mission (``armpa run --json`` and the study store).

    The common header (``layer = "mission"``, the solver pair as ``solver``,
    ``instance``, ``seed``, ``settings_hash`` of the whole configuration), then
    :meth:`MissionResult.summary` and the package ``version``.
    """
    from armpa_opt.core.result import row_header
    from armpa_opt.core.version import __version__

    row = row_header(layer="mission", solver=f"{result.mission_solver}+{result.motion_solver}",
                     instance=instance, seed=result.seed, settings=config)
    row.pop("settings")  # the configuration is long; its hash identifies it
    row.update(result.summary())
    row["version"] = __version__
    return row
