"""A whole mission flown with the compiled kernels equals the one flown without them.

The loop plans on its forecast of the current (a vortex snapshot, a bias and the
HADCP corrections), which the fused path cost evaluates itself; the numpy code
is the reference. With planning time kept out of the clock (CPU seconds would
otherwise change the timeline) the two runs make the same decisions. (The
agreement of the costs themselves, to 1e-9, is held by tests/motion/test_fastcost.py.)
The compiled runs read the analytic field (``current_sampling="exact"``); the
loop's default, the bicubic table, is compared with it last.
"""

from dataclasses import replace

import pytest

from armpa_opt.synchron import EventKind
from armpa_opt.world import _kernels
from armpa_opt.world.current import VortexCurrent

from .test_harness import harness, open_water, square_network

pytestmark = pytest.mark.skipif(not _kernels.AVAILABLE, reason="numba not installed")


def _run(monkeypatch, enabled, sampling="exact"):
    with monkeypatch.context() as mp:
        mp.setattr(_kernels, "ENABLED", enabled)
        field = VortexCurrent.random((0.0, 4000.0, 0.0, 4000.0), speed_max=0.8,
                                     update_period=600.0, seed=5)
        world = replace(open_water(), current=field)
        h = harness(world, square_network(3600.0), planning_time_in_clock=False,
                    forecast_error=0.05, current_sampling=sampling)
        return h.run(seed=11)


def test_mission_with_and_without_compiled_kernels(monkeypatch):
    fast, ref = _run(monkeypatch, True), _run(monkeypatch, False)
    # the forecast was corrected by HADCP profiles, so the compiled branch had bins to weigh
    assert any(e.kind is EventKind.MOTION_REPLAN for e in ref.events)
    assert fast.route == ref.route
    assert [e.kind for e in fast.events] == [e.kind for e in ref.events]
    assert fast.route_time == pytest.approx(ref.route_time, rel=1e-9)
    assert fast.weight == pytest.approx(ref.weight, rel=1e-12)
    for a, b in zip(fast.legs, ref.legs, strict=True):
        assert a.path_time == pytest.approx(b.path_time, rel=1e-9)


def test_mission_with_the_tabulated_current(monkeypatch):
    """The loop's default (the forecast's pattern read from a bicubic table): the same
    decisions here, and path times within the table's accuracy (1e-4 relative)."""
    table, exact = _run(monkeypatch, True, "table"), _run(monkeypatch, True, "exact")
    assert table.route == exact.route
    assert [e.kind for e in table.events] == [e.kind for e in exact.events]
    assert table.route_time == pytest.approx(exact.route_time, rel=1e-4)
    assert table.route_time != exact.route_time  # the table was read, not the field
