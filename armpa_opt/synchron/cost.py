"""The closed loop's cost C_nabla, equation (7-3) of the book.

C_nabla = C_R(flown route, actual time) * f(C_p) + w_cpu * (CPU_mission + CPU_motion) / T_nabla

C_R is the mission cost (5-5) of what was actually done; f(C_p) weighs the
motion layer by how the legs' costs compare with the mission model's
expectation of them. f(C_p) uses each leg's recorded motion cost, the (6-14)
cost of the path actually flown (its flown time plus the penalties of its
violations in the true world; see :class:`~armpa_opt.synchron.result.LegRecord`),
not the cost of the plan made at departure, which the record keeps as
``planned_cost``. The book's own reading, where the motion cost of each edge
is the planner's C_p, is discussed in ``docs/synchron.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from armpa_opt.mission.evaluate import CostWeights, mission_cost
from armpa_opt.synchron.result import LegRecord, PlanRecord


def motion_factor(legs: Sequence[LegRecord]) -> float:
    """f(C_p) of (7-3): the flown legs' motion cost (+ task time) over the model's T_eps."""
    if not legs:
        return 1.0
    return sum(lg.motion_cost + lg.task_time for lg in legs) / sum(lg.expected_time for lg in legs)


def total_cost(
    *,
    budget: float,
    phi: CostWeights,
    cpu_weight: float,
    weight: float,
    route_time: float,
    legs: Sequence[LegRecord],
    cpu_time: float,
) -> float:
    """C_nabla (7-3) of a mission: NaN when no leg was flown.

    Args:
        budget: T_nabla of the mission.
        phi: Mission cost factors of (5-5).
        cpu_weight: Weight of CPU seconds relative to T_nabla.
        weight: W_R of the tasks actually done.
        route_time: T_R actually used.
        legs: The legs flown.
        cpu_time: Mission plus motion planner CPU seconds.
    """
    if not legs:
        return math.nan
    c_r = float(mission_cost(route_time, weight, budget, phi))
    # (7-3) mission cost times motion factor, plus the planners' CPU time
    return c_r * motion_factor(legs) + cpu_weight * cpu_time / budget


def with_plan_costs(
    plans: Sequence[PlanRecord], legs: Sequence[LegRecord], cpu_weight: float
) -> tuple[PlanRecord, ...]:
    """Each plan with the legs flown under it and C_nabla (7-3) of that part of the mission.

    A plan's C_R is its planned cost (5-5) and its CPU term counts its own mission
    solve and its legs' motion planning, relative to the budget it was given.
    """
    out = []
    for p in plans:
        mine = [lg for lg in legs if lg.plan == p.index]
        c = p.cost * motion_factor(mine) + cpu_weight * (
            p.cpu_time + sum(lg.cpu_time for lg in mine)
        ) / max(p.budget, 1e-9)
        out.append(replace(p, legs_flown=len(mine), total_cost=float(c)))
    return tuple(out)
