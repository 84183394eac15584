import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.world import synthetic_map


@pytest.mark.parametrize("fraction", [0.05, 0.2, 0.4])
def test_land_fraction_hits_target(fraction):
    g = synthetic_map(3000.0, 2000.0, land_fraction=fraction, smoothness=200.0, seed=1)
    assert g.shape == (200, 300)
    assert g.land_fraction == pytest.approx(fraction, abs=0.005)
    assert g.uncertain_fraction > 0


def test_deterministic_by_seed():
    a = synthetic_map(2000.0, 2000.0, seed=5)
    b = synthetic_map(2000.0, 2000.0, seed=5)
    c = synthetic_map(2000.0, 2000.0, seed=6)
    assert np.array_equal(a.values, b.values)
    assert not np.array_equal(a.values, c.values)


def test_islands_are_smooth_blobs():
    # smoothing makes few, large islands rather than salt-and-pepper cells
    from scipy import ndimage

    g = synthetic_map(5000.0, 5000.0, land_fraction=0.2, smoothness=400.0, seed=2)
    _, n = ndimage.label(g.values == 0.0)
    assert 1 <= n <= 40


def test_no_land():
    assert synthetic_map(1000.0, 1000.0, land_fraction=0.0).water_fraction == 1.0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"width": 0.0}, "width"), ({"land_fraction": 1.2}, "land_fraction"),
     ({"smoothness": -1.0}, "smoothness")],
)
def test_bad_arguments(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        synthetic_map(**kwargs)
