"""Where a simulated ARMPA mission stands between two steps of the loop."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from armpa_opt.mission.network import OperationNetwork
from armpa_opt.synchron.edgetimes import TimedNetwork
from armpa_opt.synchron.events import Event
from armpa_opt.synchron.legs import Leg
from armpa_opt.synchron.result import LegRecord, PlanRecord


@dataclass(kw_only=True)
class MissionState:
    """The mutable state of one run, stepped by the harness.

    Attributes:
        network: The mission's full operation network (S, D, T_nabla).
        node: Waypoint the vehicle is at.
        time: Simulated mission time (s).
        route: The current plan's route (``None`` once no plan could be made).
        position: Index of ``node`` along ``route``.
        plan_net: The network the current plan was made on; its ``times`` are the t_ij
            the plan expects (``None`` before the first plan).
        kappa: Observed-speed factor the current plan's travel times were scaled by.
        plan_deadline: Mission time the current plan was made to end by (T_nabla less the
            reserve withheld at that plan).
        fallback: Whether the vehicle is heading for D the fastest way, tasks skipped.
        message: Why the mission ended badly, if it did.
        flown: Waypoints visited, in order, the start included.
        traversed: Edges flown, in order.
        blocked: Edges of failed legs (left out of every later plan).
        observed: Travel seconds flown on the legs reached so far.
        predicted: What the mission model (before scaling by kappa) predicted for them.
        plans: Mission plans made so far.
        legs: Legs flown so far.
        events: The timeline so far.
        cpu_mission: Mission planner CPU seconds so far.
        cpu_motion: Motion planner CPU seconds so far.
        waiting: Wall seconds spent waiting for a leg's initial path.
        pending_wait: Planning time waited for at the current waypoint not yet booked.
        listener: Called with each event as it happens.
    """

    network: OperationNetwork
    node: int
    time: float = 0.0
    route: tuple[int, ...] | None = ()
    position: int = 0
    plan_net: TimedNetwork | None = None
    kappa: float = 1.0
    plan_deadline: float = float("inf")
    fallback: bool = False
    message: str = ""
    flown: list[int] = field(default_factory=list)
    traversed: list[tuple[int, int]] = field(default_factory=list)
    blocked: list[tuple[int, int]] = field(default_factory=list)
    observed: float = 0.0
    predicted: float = 0.0
    plans: list[PlanRecord] = field(default_factory=list)
    legs: list[LegRecord] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    cpu_mission: float = 0.0
    cpu_motion: float = 0.0
    waiting: float = 0.0
    pending_wait: float = 0.0
    listener: Callable[[Event], None] | None = None

    @classmethod
    def begin(
        cls, network: OperationNetwork, listener: Callable[[Event], None] | None = None
    ) -> MissionState:
        """The state at S, time 0, before the first plan."""
        return cls(
            network=network,
            node=network.start,
            flown=[network.start],
            listener=listener,
        )

    @property
    def at_destination(self) -> bool:
        """Whether the vehicle is at D."""
        return self.node == self.network.end

    @property
    def route_ahead(self) -> tuple[int, ...]:
        """The rest of the current route, from the current waypoint on."""
        return self.route[self.position :] if self.route else ()

    def emit(self, event: Event) -> None:
        """Append an event to the timeline and pass it to the listener."""
        self.events.append(event)
        if self.listener is not None:
            self.listener(event)

    def adopt(self, route: tuple[int, ...] | None) -> None:
        """Follow a new route from the current waypoint (``None``: no route, the loop ends)."""
        self.route, self.position = route, 0

    def next_leg(self) -> Leg:
        """The next leg of the current route as the current plan expects it."""
        net, plan, j = self.network, self.plan_net, self.route[self.position + 1]
        e = net.edge_index[(self.node, j)]
        has_task = bool(net.has_task[e]) and not self.fallback
        task_time = float(net.durations[e]) if has_task else 0.0
        # a skipped task earns nothing; an edge without a task its neutral weight
        earned = 0.0 if (net.has_task[e] and not has_task) else float(net.weights[e])
        travel = float(plan.travel[plan.edge_index[(self.node, j)]])
        return Leg(
            index=len(self.legs),
            plan=len(self.plans) - 1,
            i=self.node,
            j=j,
            start=net.positions[self.node],
            goal=net.positions[j],
            start_time=self.time,
            has_task=has_task,
            task_time=task_time,
            # T_eps: the time the current plan expects for this leg
            expected=travel + task_time,
            model_travel=travel / self.kappa,
            weight=earned,
        )

    def wait(self, seconds: float) -> None:
        """Advance the clock by planning time the vehicle waits for at its waypoint (7-2)."""
        self.time += seconds
        self.pending_wait += seconds

    def _book(self, record: LegRecord) -> None:
        """Log a leg and move the clock to its end (the wait before it is spent)."""
        self.legs.append(record)
        self.time = record.start_time + record.elapsed
        self.pending_wait = 0.0

    def complete(self, record: LegRecord, model_travel: float) -> None:
        """Move the vehicle to the end of a flown leg, its task done."""
        self._book(record)
        self.traversed.append((record.i, record.j))
        self.node = record.j
        self.flown.append(record.j)
        self.position += 1
        self.observed += record.path_time
        self.predicted += model_travel

    def abort(self, record: LegRecord, back: bool) -> None:
        """Book a failed leg: its edge is blocked; the vehicle is at ``i`` again if ``back``."""
        self._book(record)
        self.blocked.append((record.i, record.j))
        if not back:
            self.route = None

    def slowdown(self, adapt: bool, low: float = 0.5, high: float = 3.0) -> float:
        """Observed travel time over the model's prediction on the legs flown, in [low, high].

        The bounds are what the forecast current can explain (see the harness); 1 when
        nothing has been flown or adaptation is off.
        """
        if not adapt or self.predicted <= 0:
            return 1.0
        return min(max(self.observed / self.predicted, low), high)
