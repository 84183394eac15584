"""Settings of the Synchron closed loop."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.evaluate import CostWeights


@dataclass(frozen=True, kw_only=True)
class SynchronConfig:
    """Settings of the closed loop (solver settings live with the solvers).

    Attributes:
        objective: Mission objective handed to the mission planner ("book" or "orienteering").
        late_tolerance: Seconds a leg may exceed T_eps before it counts as late.
        time_reserve: Fraction of the remaining time withheld from the mission planner: the
            mission model's t_ij ignores currents and detours, so a route planned to the
            last second of T_nabla overruns it.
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
        concurrent: Plan the next leg in a worker while the current one is flown.
        phi: Mission cost factors (5-5); Phi5 = 1000 makes overstepping T_nabla by 0.1 %
            double C_R, the "big penalty" the book asks for.
        cpu_weight: Weight of CPU seconds (relative to T_nabla) in C_nabla (7-3).
    """

    objective: str = "book"
    late_tolerance: float = 0.0
    time_reserve: float = 0.03
    adapt_speed: bool = True
    obstacle_margin: float = 20.0
    update_period: float = 120.0
    replan_iterations: int | None = 40
    mission_time_limit: float | None = 20.0
    max_mission_plans: int = 25
    kinematics: str = "crab"
    samples: int = 80
    concurrent: bool = False
    phi: CostWeights = field(default_factory=lambda: CostWeights(phi5=1000.0))
    cpu_weight: float = 1.0

    def __post_init__(self) -> None:
        if self.objective not in ("book", "orienteering"):
            raise ConfigError(
                "objective", f"must be 'book' or 'orienteering', got {self.objective!r}"
            )
        if not 0.0 <= self.time_reserve < 1.0:
            raise ConfigError("time_reserve", f"must lie in [0, 1), got {self.time_reserve!r}")
        for name in ("late_tolerance", "cpu_weight", "obstacle_margin"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(name, f"must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.update_period) and self.update_period > 0):
            raise ConfigError("update_period", f"must be > 0 seconds, got {self.update_period!r}")
        if self.max_mission_plans < 1:
            raise ConfigError("max_mission_plans", "must be >= 1")
