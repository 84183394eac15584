import pytest

from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.world import ShearCurrent, UniformCurrent, Vehicle


@pytest.fixture(scope="session")
def shear_problem():
    """Zermelo leg: V = 2, D = 1000 m along x, u = 0.002 y."""
    return make_leg_problem([0, 0, 50], [1000, 0, 50], current=ShearCurrent(0.002),
                            vehicle=Vehicle(speed=2.0), samples=80)


@pytest.fixture(scope="session")
def uniform_problem():
    return make_leg_problem([0, 0, 40], [800, 300, 40], current=UniformCurrent(0.4, -0.3),
                            vehicle=Vehicle(speed=2.0), samples=60)
