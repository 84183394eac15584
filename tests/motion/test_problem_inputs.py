import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.world import UniformCurrent, whitsunday_map


@pytest.fixture(scope="module")
def grid():
    return whitsunday_map()


def test_window_is_not_the_bare_box_of_the_ends():
    p = make_leg_problem([0, 0, 50], [1000, 0, 50])
    xmin, xmax, ymin, ymax = p.bounds
    assert ymax - ymin >= 1000 and xmax - xmin >= 2000
    assert np.all(p.lower[2::3] == 0) and np.all(p.upper[2::3] == 100)


def test_map_window_is_clipped(grid):
    p = make_leg_problem([9000, 8000, 30], [9500, 8600, 30], grid=grid)
    assert p.bounds[1] <= grid.extent[1] and p.grid.shape[0] <= 350


def test_start_on_land(grid):
    with pytest.raises(InputError, match="start.*coast"):
        make_leg_problem([8275, 1485, 30], [5000, 5000, 30], grid=grid)


def test_goal_outside_map(grid):
    with pytest.raises(InputError, match="goal.*outside the map"):
        make_leg_problem([500, 500, 30], [20_000, 500, 30], grid=grid)


def test_zero_length_leg():
    with pytest.raises(InputError, match="zero-length"):
        make_leg_problem([10, 10, 10], [10, 10, 10.2])


def test_depth_out_of_range():
    with pytest.raises(InputError, match="depth"):
        make_leg_problem([0, 0, 150], [100, 0, 10])


def test_current_stronger_than_vehicle_everywhere():
    with pytest.raises(InputError, match="unreachable"):
        make_leg_problem([0, 0, 10], [1000, 0, 10], current=UniformCurrent(3.0, 0.0))


def test_bad_settings():
    with pytest.raises(ConfigError):
        make_leg_problem([0, 0, 10], [1000, 0, 10], kinematics="fly")
    with pytest.raises(InputError):
        make_leg_problem([0, 0], [1000, 0, 10])
