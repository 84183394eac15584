"""The loop's decisions do not drift: pinned missions with planning time out of the clock.

With planning time out of the mission clock (``planning_time_in_clock = false``) a
mission is a function of its seed alone: the same routes, legs and events on any
machine load. These three small missions were flown by the code at commit 20ed07a
(before the Synchron split, the warm-start channel, the seed and config clean-up);
a refactor must give the same route and the same route time, and a deliberate change
of the model updates the pins and says why in its commit. Times are compared to
1e-9 relative, not to the last digit, so that a numpy or numba release that rounds
differently does not read as a change of decisions; the last-digit comparison before
and after a change is made side by side (see docs/architecture.md).
"""

import pytest

from armpa_opt import run_mission

SMALL = {"network": {"nodes_min": 10, "nodes_max": 10, "n_tasks": 6, "budget": 9000},
         "solvers": {"mission_options": {"pop_size": 12, "iterations": 8},
                     "motion_options": {"pop_size": 12, "iterations": 8}},
         "loop": {"replan_iterations": 3, "planning_time_in_clock": False}}

PINNED = {
    1: ((8, 3, 7, 5, 6, 0, 9), 6753.562760817471, 29),
    2: ((0, 7, 9, 3, 8, 1, 6), 8719.998144973824, 30),
    3: ((0, 8, 9, 5, 2, 6), 7610.988446538276, 22),
}


@pytest.mark.parametrize("seed", sorted(PINNED))
def test_a_mission_out_of_the_clock_flies_as_pinned(seed):
    route, route_time, n_events = PINNED[seed]
    result = run_mission(SMALL, seed=seed)
    assert result.route == route
    assert result.route_time == pytest.approx(route_time, rel=1e-9)
    assert len(result.events) == n_events


@pytest.mark.parametrize("seed", [1, 3])
def test_a_mission_flies_the_same_to_the_last_digit_on_two_threads(seed):
    """The population's paths costed on helper threads: the same decisions, bit for bit."""
    from armpa_opt.core.threads import set_compute_threads

    wide = {**SMALL, "solvers": {**SMALL["solvers"],  # populations the threads split
                                 "motion_options": {"pop_size": 32, "iterations": 8}}}
    one = run_mission(wide, seed=seed)
    set_compute_threads(2)
    try:
        two = run_mission(wide, seed=seed)
    finally:
        set_compute_threads(None)
    assert (two.route, two.route_time, len(two.events)) == (
        one.route, one.route_time, len(one.events))
