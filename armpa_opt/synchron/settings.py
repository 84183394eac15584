"""Settings of the Synchron closed loop: the ``[loop]`` table of an ARMPA formulation.

The ``[loop]`` table of ``formulations/armpa_ch7.toml`` declares the defaults
(it is the one place they are written): :class:`SynchronConfig` validates a
``[loop]`` table, fills the keys it leaves out from the shipped file and is what
the harness runs with.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, ValidationError

from armpa_opt.core.config import FromFormulation, validation_to_config_error
from armpa_opt.mission.evaluate import CostWeights

__all__ = ["SynchronConfig"]


class SynchronConfig(FromFormulation):
    """Settings of the closed loop (solver settings live with the solvers).

    It is the ``[loop]`` table of an ARMPA formulation: every key left out takes
    the value of ``[loop]`` in the shipped ``armpa_ch7.toml``, the one place the
    defaults are written; a bad value raises
    :class:`~armpa_opt.core.errors.ConfigError` naming the field, whether the
    settings come from a file or from ``SynchronConfig(samples=60)``.

    Attributes:
        objective: Mission objective handed to the mission planner ("book" or "orienteering").
        late_tolerance: Seconds a leg may exceed T_eps before it counts as late.
        replan_trigger: When a late leg re-plans the mission: "slack" (default) once the
            route ahead, at the plan's t_ij, no longer fits the time the plan was made for
            (T_nabla less the reserve withheld at that plan); "late" at every late leg, the
            book's strict reading (T_p + delta > T_eps + ``late_tolerance``).
        time_reserve: Fraction of the remaining time withheld from the mission planner: the
            mission model's t_ij ignores currents and detours, so a route planned to the
            last second of T_nabla overruns it.
        reserve_min: Seconds always withheld with ``time_reserve`` (the larger of the two,
            at most the time left): near the end of a mission 3 % of what is left no
            longer covers one late leg, and a plan ending a few seconds before T_nabla is
            then overrun.
        adapt_speed: Re-plan with the effective speed observed on the legs flown so far
            (travel time over straight-line time at |v|), so the new plan's t_ij anticipate
            what the first plan's could not.
        obstacle_margin: Clearance (m) the motion planner keeps from sensed obstacle boundaries.
        update_period: Seconds between environment updates inside a leg.
        replan_iterations: Iteration budget of an in-leg motion re-plan (warm-started).
        mission_time_limit: Wall-clock limit of one mission plan (exact solvers).
        max_mission_plans: Safety bound on the number of mission plans.
        kinematics: Motion kinematics model ("crab" or "book").
        samples: Sample points per leg path.
        current_sampling: How the motion planner's compiled cost reads a vortex current:
            "table" (default: a bicubic table per leg window, error below 1e-4 of the
            vehicle speed, measured when it is built) or "exact" (the analytic field at
            every sample; see :class:`~armpa_opt.motion.problem.LegProblem`).
        concurrent: Plan the next leg in a worker while the current one is flown.
        phi: Mission cost factors (5-5); Phi5 = 1000 makes overstepping T_nabla by 0.1 %
            double C_R, the "big penalty" the book asks for.
        cpu_weight: Weight of CPU seconds (relative to T_nabla) in C_nabla (7-3).
        planning_time_in_clock: Advance the mission clock by the planning time the vehicle
            waits for at a waypoint (7-2): CPU seconds when sequential, the time blocked
            when concurrent. Runs with it on repeat only up to the CPU times' jitter.
        current_knowledge: What the planners plan on: "forecast" (the last pattern,
            corrected by the HADCP) or "foresight" (the true field, every future snapshot).
        edge_times: Mission edge times t_ij: "current" (the known current along the
            straight edge, crab model) or "still_water" (the book's d/|v|).
        hadcp_range: Farthest HADCP bin ahead of the vehicle, m.
        hadcp_noise: HADCP measurement noise per velocity component, m/s.
        replan_threshold: Departure (m/s) of a HADCP profile from the forecast that
            corrects the forecast and triggers a motion re-plan.
        obstacle_trigger: When a sonar measurement re-plans the leg: "conflict" (default)
            when the path ahead no longer keeps its margins from what is sensed now;
            "change" also whenever an obstacle enters or leaves the sonar's view, even
            with the path ahead clear of it.
        forecast_error: Standard deviation (m/s per horizontal component) of the bias each
            current pattern is issued with.
        leg_retries: Times a leg whose path cannot be planned (or only across the coast or
            a sensed obstacle) is planned again before it fails; the vehicle waits
            ``retry_wait`` seconds at its waypoint before each attempt (moving obstacles
            move on, the current pattern may change).
        retry_wait: Seconds waited at the waypoint before each such attempt.
        abandon_late_legs: Give a leg up (at departure or at an in-leg re-plan) when its
            planned arrival leaves no time for the fastest way on to D by T_nabla while
            the fastest way from its start that avoids it still fits (with the reserve):
            the vehicle turns back and the mission is planned again without the leg.
    """

    defaults_from = ("armpa_ch7", "loop")

    objective: Literal["book", "orienteering"]
    late_tolerance: float = Field(ge=0)
    replan_trigger: Literal["slack", "late"]
    time_reserve: float = Field(ge=0, lt=1)
    reserve_min: float = Field(ge=0)
    adapt_speed: bool
    obstacle_margin: float = Field(ge=0, le=1000)
    update_period: float = Field(gt=0)
    replan_iterations: int | None = Field(ge=1, le=10_000)
    mission_time_limit: float | None = Field(gt=0)
    max_mission_plans: int = Field(ge=1, le=10_000)
    kinematics: Literal["crab", "book"]
    samples: int = Field(ge=10, le=2000)
    current_sampling: Literal["exact", "table"]
    concurrent: bool
    cpu_weight: float = Field(ge=0)
    phi: CostWeights
    planning_time_in_clock: bool
    current_knowledge: Literal["forecast", "foresight"]
    edge_times: Literal["current", "still_water"]
    hadcp_range: float = Field(gt=0, le=10_000)
    hadcp_noise: float = Field(ge=0, le=1)
    replan_threshold: float = Field(gt=0, le=10)
    obstacle_trigger: Literal["conflict", "change"]
    forecast_error: float = Field(ge=0, le=5)
    leg_retries: int = Field(ge=0, le=20)
    retry_wait: float = Field(ge=0, le=3600)
    abandon_late_legs: bool

    def __init__(self, **data: Any) -> None:
        # built in code (``SynchronConfig(samples=60)``) as when read from a file:
        # a bad value is a ConfigError naming the field
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise validation_to_config_error(exc, type(self)) from None
