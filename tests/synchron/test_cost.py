"""Equation (7-3), C_nabla, on hand-computed examples."""

import math

import numpy as np
import pytest

from armpa_opt.mission.evaluate import CostWeights
from armpa_opt.synchron.cost import motion_factor, total_cost, with_plan_costs
from armpa_opt.synchron.result import LegRecord, PlanRecord


def leg(plan, motion_cost, task_time, expected, cpu_time):
    return LegRecord(
        plan=plan,
        i=0,
        j=1,
        start_time=0.0,
        path_time=motion_cost,
        task_time=task_time,
        expected_time=expected,
        weight=1.0,
        has_task=task_time > 0,
        motion_replans=0,
        motion_cost=motion_cost,
        collision=False,
        violations={},
        cpu_time=cpu_time,
        path=np.zeros((2, 3)),
        path_times=np.zeros(2),
    )


def plan(index, cost, cpu_time, budget=1000.0):
    return PlanRecord(
        index=index,
        start=0,
        start_time=0.0,
        budget=budget,
        route=(0, 1),
        route_time=0.0,
        weight=0.0,
        cost=cost,
        status="optimal",
        cpu_time=cpu_time,
        reason="initial",
    )


LEGS = [leg(0, 300.0, 0.0, 350.0, 2.0), leg(0, 400.0, 100.0, 400.0, 2.0)]


def test_motion_factor_is_leg_cost_over_expected_time():
    # (300 + 400 + 100) / (350 + 400)
    assert motion_factor(LEGS) == pytest.approx(800 / 750, rel=1e-15)
    assert motion_factor([]) == 1.0


def test_total_cost_of_a_mission():
    # C_R (5-5) = |900 - 1000| / 1000 + 10 / 20 = 0.6, within budget so no penalty;
    # C_nabla = 0.6 * 800/750 + 2 * 5 / 1000 = 0.65
    cost = total_cost(
        budget=1000.0,
        phi=CostWeights(),
        cpu_weight=2.0,
        weight=20.0,
        route_time=900.0,
        legs=LEGS,
        cpu_time=5.0,
    )
    assert cost == pytest.approx(0.65, rel=1e-12)
    no_legs = total_cost(
        budget=1000.0,
        phi=CostWeights(),
        cpu_weight=2.0,
        weight=20.0,
        route_time=0.0,
        legs=[],
        cpu_time=0.0,
    )
    assert math.isnan(no_legs)


def test_each_plan_is_costed_with_its_own_legs():
    first, second = with_plan_costs([plan(0, 0.6, 1.0), plan(1, 0.5, 3.0)], LEGS, 2.0)
    # 0.6 * 800/750 + 2 * (1 + 2 + 2) / 1000
    assert first.total_cost == pytest.approx(0.65, rel=1e-12) and first.legs_flown == 2
    # no leg flown under the second plan: f = 1, its own CPU only
    assert second.total_cost == pytest.approx(0.5 + 2 * 3 / 1000, rel=1e-12)
    assert second.legs_flown == 0


def test_mission_row_has_the_common_header_and_strict_json():
    import json

    from armpa_opt.core.jsonio import dumps
    from armpa_opt.synchron.config import ArmpaConfig, build_mission
    from armpa_opt.synchron.result import mission_row

    cfg = ArmpaConfig.model_validate({
        "seed": 2,
        "network": {"nodes_min": 8, "nodes_max": 9, "n_tasks": 6, "budget": 6000.0},
        "loop": {"samples": 30},
        "solvers": {"mission_options": {"pop_size": 10, "iterations": 5},
                    "motion_options": {"pop_size": 10, "iterations": 5}},
        "world": {"map": {"source": "synthetic", "width_km": 4.0, "height_km": 4.0,
                          "land_fraction": 0.05},
                  "current": {"kind": "uniform", "u": 0.1},
                  "obstacles": {"n_static": 0, "n_buoyant": 0}},
    })
    _, _, harness = build_mission(cfg)
    result = harness.run(seed=2)
    row = mission_row(result, instance="test", config=cfg)
    assert list(row)[:5] == ["layer", "solver", "instance", "seed", "settings_hash"]
    assert row["layer"] == "mission" and row["solver"] == "de+de" and row["seed"] == 2
    other = cfg.model_copy(update={"seed": 3})
    assert mission_row(result, instance="test", config=other)["settings_hash"] != \
        row["settings_hash"]
    json.loads(dumps(row))  # strict JSON: no NaN
