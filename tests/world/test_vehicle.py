import math

import pytest
from pydantic import ValidationError

from armpa_opt.world import REMUS_100, Vehicle


def test_remus_defaults():
    v = REMUS_100
    assert (v.speed, v.u_max, v.sway_max, v.depth_min, v.depth_max, v.range) == (
        2.5, 2.7, 0.5, 0.0, 100.0, 55_000.0)
    assert v.yaw_rate_max == pytest.approx(math.radians(17.0))
    assert v.endurance == pytest.approx(22_000.0)


def test_frozen():
    with pytest.raises(ValidationError):
        REMUS_100.speed = 3.0


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [({"speed": -1.0}, "speed"), ({"spede": 2.0}, "spede"),
     ({"depth_min": 50.0, "depth_max": 10.0}, "depth_max"), ({"u_max": 2.0}, "u_max"),
     ({"yaw_rate_max_deg": 400.0}, "yaw_rate_max_deg")],
)
def test_invalid(kwargs, needle):
    with pytest.raises(ValidationError, match=needle):
        Vehicle(**kwargs)
