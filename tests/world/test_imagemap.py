import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.world import GridMap, map_from_image, render_map_image
from armpa_opt.world.imagemap import LAND_RGB, SHALLOW_RGB, WATER_RGB, classes_of


@pytest.mark.parametrize("noise", [10.0, 25.0])
def test_kmeans_recovers_whitsunday(whitsunday, tmp_path, noise):
    path = tmp_path / "whitsunday.png"
    img = render_map_image(whitsunday, path, noise=noise, seed=7)
    assert img.shape == (1000, 1000, 3)
    clustered = map_from_image(path, resolution=10.0, seed=0)
    agreement = np.mean(classes_of(clustered) == classes_of(whitsunday))
    assert agreement >= 0.95
    assert clustered.land_fraction == pytest.approx(whitsunday.land_fraction, abs=0.01)


def test_jpeg_works(tmp_path):
    v = np.ones((60, 80))
    v[10:30, 10:40] = 0.0
    v[30:34, 10:40] = 0.5
    g = GridMap(v)
    path = tmp_path / "m.jpg"
    render_map_image(g, path, noise=5.0, seed=1)
    out = map_from_image(path, resolution=25.0, origin=(1000.0, 2000.0))
    assert out.resolution == 25.0 and out.origin == (1000.0, 2000.0)
    assert np.mean(classes_of(out) == classes_of(g)) >= 0.95


def test_clusters_named_by_colour_not_index(tmp_path):
    # the same three colours in different proportions and places, several seeds
    rng = np.random.default_rng(3)
    for seed in range(4):
        truth = rng.integers(0, 3, size=(40, 40))
        palette = np.array([LAND_RGB, SHALLOW_RGB, WATER_RGB], dtype=np.uint8)
        from PIL import Image

        path = tmp_path / f"c{seed}.png"
        Image.fromarray(palette[truth]).save(path)
        out = map_from_image(path, seed=seed)
        assert np.array_equal(classes_of(out)[::-1], truth)


def test_image_rows_run_north_to_south(tmp_path):
    v = np.ones((20, 20))
    v[:5] = 0.0  # land along the southern edge
    path = tmp_path / "south.png"
    render_map_image(GridMap(v), path, noise=0.0)
    from PIL import Image

    img = np.asarray(Image.open(path))
    assert tuple(img[-1, 0]) == LAND_RGB  # bottom of the picture
    assert map_from_image(path).values[0, 0] == 0.0


def test_single_colour_image_is_all_water(tmp_path):
    path = tmp_path / "water.png"
    render_map_image(GridMap.all_water(300.0, 300.0), path, noise=10.0, seed=0)
    assert map_from_image(path).water_fraction == 1.0


def test_bad_image_inputs(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        map_from_image(tmp_path / "nope.png")
    junk = tmp_path / "junk.png"
    junk.write_text("this is not an image")
    with pytest.raises(InputError, match="not a readable image"):
        map_from_image(junk)
    with pytest.raises(InputError):
        map_from_image(tmp_path)  # a folder
    good = tmp_path / "g.png"
    render_map_image(GridMap.all_water(100.0, 100.0), good)
    with pytest.raises(ConfigError, match="resolution"):
        map_from_image(good, resolution=-1.0)
    with pytest.raises(ConfigError, match="uncertain_value"):
        map_from_image(good, uncertain_value=0.9)
