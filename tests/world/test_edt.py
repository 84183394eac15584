"""The compiled distance transform equals scipy's ``distance_transform_edt`` bit for bit."""

import numpy as np
import pytest
from scipy import ndimage

from armpa_opt.world import _kernels as K
from armpa_opt.world._edt import distance_to_background
from armpa_opt.world.coastline import whitsunday_map


@pytest.mark.parametrize("seed", range(6))
def test_random_masks_equal_scipy(seed):
    rng = np.random.default_rng(seed)
    for _ in range(10):
        ny, nx = (int(n) for n in rng.integers(1, 120, 2))
        mask = rng.random((ny, nx)) < rng.uniform(0.3, 0.999)
        mask[rng.integers(ny), rng.integers(nx)] = False  # at least one background cell
        assert np.array_equal(distance_to_background(mask), ndimage.distance_transform_edt(mask))


def test_shapes_and_corner_cases():
    one = np.zeros((1, 1), dtype=bool)
    assert distance_to_background(one).tolist() == [[0.0]]
    line = np.ones((1, 9), dtype=bool)
    line[0, 4] = False
    assert distance_to_background(line).tolist() == [[4, 3, 2, 1, 0, 1, 2, 3, 4]]
    tall = np.ones((7, 1), dtype=bool)
    tall[6, 0] = False
    assert distance_to_background(tall)[:, 0].tolist() == [6, 5, 4, 3, 2, 1, 0]
    blob = np.ones((50, 60), dtype=bool)
    blob[20:25, 30:33] = False
    assert np.array_equal(distance_to_background(blob), ndimage.distance_transform_edt(blob))


@pytest.mark.skipif(not K.AVAILABLE, reason="numba not installed")
def test_the_built_in_map_clearance_is_unchanged(monkeypatch):
    grid = whitsunday_map()
    fast = np.array(grid.clearance)
    monkeypatch.setattr(K, "ENABLED", False)  # scipy's transform
    fresh = type(grid)(grid.values, resolution=grid.resolution, origin=grid.origin)
    assert np.array_equal(fast, fresh.clearance)
