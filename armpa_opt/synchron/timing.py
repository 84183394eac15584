"""The mission model's edge times in the loop: what a plan expects each leg to take.

At every mission plan the network left is timed by the chosen model
(``edge_times``): the known current along each straight edge, or the book's
still-water ``d/|υ|`` (:mod:`armpa_opt.synchron.edgetimes`). The travel times
are then scaled by the observed-speed factor κ, the flown travel time over the
model's prediction on the legs flown so far, bounded by what the forecast can
explain: between the smallest and the largest ratio of the known-current
times to the model's, widened by a detour allowance.
"""

from __future__ import annotations

from armpa_opt.mission.network import OperationNetwork
from armpa_opt.synchron.edgetimes import (
    TimedNetwork,
    current_travel_times,
    still_water_travel_times,
)
from armpa_opt.synchron.forecast import CurrentKnowledge
from armpa_opt.synchron.settings import SynchronConfig
from armpa_opt.synchron.state import MissionState

__all__ = ["DETOUR_ALLOWANCE", "KAPPA_RANGE", "timed_network"]

DETOUR_ALLOWANCE = 0.25
"""How much longer than its straight edge a leg's path may be (obstacles, spline bends)."""
KAPPA_RANGE = (0.5, 3.0)
"""Outer bounds of the observed-speed factor whatever the forecast says."""


def timed_network(
    net: OperationNetwork,
    state: MissionState,
    knowledge: CurrentKnowledge,
    cfg: SynchronConfig,
) -> TimedNetwork:
    """``net`` timed by the mission model and scaled by κ (stored in ``state.kappa``)."""
    speed = state.network.speed
    still = still_water_travel_times(net, speed)
    # t_ij of the current the planners know, along the straight edge (crab model)
    knowledge.update(state.time)
    known = current_travel_times(net, knowledge.field, state.time, speed, cfg.kinematics)
    model = known if cfg.edge_times == "current" else still
    # kappa may only stretch the model's times as far as the forecast can explain
    ratio = known / model
    low = max(float(ratio.min()) / (1.0 + DETOUR_ALLOWANCE), KAPPA_RANGE[0])
    high = min(float(ratio.max()) * (1.0 + DETOUR_ALLOWANCE), KAPPA_RANGE[1])
    state.kappa = state.slowdown(cfg.adapt_speed, low, max(high, low))
    return TimedNetwork(net, model * state.kappa)
