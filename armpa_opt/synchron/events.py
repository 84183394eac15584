"""The event timeline of a simulated ARMPA mission."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any


class EventKind(Enum):
    """What happened at a point of the simulated mission."""

    MISSION_PLAN = "mission_plan"
    """The mission planner produced a route (first plan or re-plan)."""
    MISSION_REPLAN = "mission_replan"
    """The mission is re-planned from the waypoint reached (a late leg, a failed leg, or
    an attempt to take tasks up again after a fallback)."""
    LEG_START = "leg_start"
    """The vehicle leaves a waypoint along a freshly planned path."""
    MOTION_REPLAN = "motion_replan"
    """The world changed during a leg and the motion planner re-planned."""
    TASK_DONE = "task_done"
    """The task on the edge just traversed was carried out."""
    ARRIVAL = "arrival"
    """The vehicle reached a waypoint."""
    COLLISION = "collision"
    """The executed path entered land, an uncertain cell or an obstacle boundary."""
    LEG_RETRY = "leg_retry"
    """No collision-free path could be planned for the next leg: the vehicle waits at its
    waypoint (``retry_wait``) and plans the leg again."""
    LEG_FAILED = "leg_failed"
    """The vehicle could not make good a leg (the current beats it, or no path could be
    planned): it heads back to the leg's start and the edge is left out."""
    FALLBACK = "fallback"
    """No route fits the remaining time: heading for the destination the fastest way."""
    SUCCESS = "success"
    """The destination was reached within the available time."""
    FAILURE = "failure"
    """The mission ended without reaching the destination within the available time."""


@dataclass(frozen=True)
class Event:
    """One entry of the timeline.

    Attributes:
        time: Simulated mission time in seconds.
        kind: What happened.
        node: Waypoint concerned (current or target), if any.
        detail: JSON-ready details (reason, route, times, CPU seconds, ...).
    """

    time: float
    kind: EventKind
    node: int | None = None
    detail: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"time": self.time, "kind": self.kind.value, "node": self.node, **self.detail}
