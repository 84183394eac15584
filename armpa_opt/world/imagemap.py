"""The book's map pipeline: an RGB image clustered by k-means into a value grid (6.1.1).

Pixels are clustered on their colour with scikit-learn's ``KMeans`` (3
clusters, the objective (6-1)), fitted to the image's palette of distinct
colours (see :func:`cluster_colours`); the clusters are then named **by colour**, not
by index: the bluest centroid (largest blue − red) is water, the least blue
is coast/land, the remaining one uncertain/shallow. One pixel is one cell;
image row 0 is the northern edge (the usual image orientation), grid row 0
the southern one.

:func:`render_map_image` draws a :class:`GridMap` as such an image (water
blue, shallow band lighter blue, land brown, plus seeded pixel noise) so the
pipeline can be run on the real default map and checked against it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.io import read_bytes
from armpa_opt.core.rng import as_generator
from armpa_opt.world.coastline import SHALLOW_VALUE
from armpa_opt.world.grid import MAX_CELLS, WATER_MIN, GridMap

WATER_RGB = (30, 90, 200)
"""Colour of open water in rendered maps."""
SHALLOW_RGB = (130, 185, 235)
"""Colour of the shallow/uncertain band."""
LAND_RGB = (140, 95, 50)
"""Colour of land (brown)."""

_MERGE_DISTANCE = 40.0  # RGB units: centroids closer than this are one colour class
_QUANTUM = 8  # colour bin width (RGB units) of the palette k-means is fitted to


def classes_of(grid: GridMap) -> np.ndarray:
    """Class per cell: 0 coast/land, 1 uncertain/shallow, 2 water."""
    v = grid.values
    return np.where(v <= 0.0, 0, np.where(v < WATER_MIN, 1, 2)).astype(np.int8)


def render_map_image(grid: GridMap, path: str | Path | None = None, *, noise: float = 10.0,
                     seed: int | np.random.Generator | None = 0) -> np.ndarray:
    """Draw ``grid`` as an RGB image (north up), optionally saving it.

    Args:
        grid: The map to draw.
        path: Where to write the image (PNG or JPEG by suffix); None only returns it.
        noise: Standard deviation of the Gaussian pixel noise, RGB units.
        seed: Seed or generator of the noise.

    Returns:
        ``(ny, nx, 3)`` uint8 image, row 0 the northern edge.
    """
    if not (math.isfinite(noise) and noise >= 0):
        raise ConfigError("noise", f"must be >= 0, got {noise}")
    palette = np.array([LAND_RGB, SHALLOW_RGB, WATER_RGB], dtype=float)
    img = palette[classes_of(grid)][::-1]
    if noise:
        img = img + as_generator(seed).normal(0.0, noise, img.shape)
    img = np.clip(np.round(img), 0, 255).astype(np.uint8)
    if path is not None:
        from PIL import Image

        Image.fromarray(img, mode="RGB").save(Path(path))
    return img


def read_image(path: str | Path) -> np.ndarray:
    """Read an image file as ``(h, w, 3)`` uint8 RGB.

    Raises:
        InputError: If the file is missing, unreadable or not an image.
    """
    import io

    from PIL import Image

    p = Path(path)
    data = read_bytes(p)
    if not data:
        raise InputError(f"{p}: file is empty, not an image")
    try:
        with Image.open(io.BytesIO(data)) as im:
            width, height = im.size
            if width * height > MAX_CELLS:
                raise InputError(f"{p}: image of {width}×{height} pixels is larger than the "
                                 f"{MAX_CELLS:,} cells a map may have")
            rgb = np.asarray(im.convert("RGB"))
    except InputError:
        raise
    # Pillow reports broken files as OSError (UnidentifiedImageError, truncated data),
    # ValueError, SyntaxError (broken PNG chunks), EOFError or DecompressionBombError
    except (OSError, ValueError, SyntaxError, EOFError, Image.DecompressionBombError) as exc:
        raise InputError(f"{p}: not a readable image file ({exc})") from None
    if rgb.ndim != 3 or rgb.shape[0] < 1 or rgb.shape[1] < 1:
        raise InputError(f"{p}: image has no pixels")
    return rgb


def cluster_colours(pixels: np.ndarray, *, seed: int | None = 0, n_init: int = 4) -> np.ndarray:
    """Class of each RGB pixel (0 coast, 1 uncertain, 2 water) by k-means on colour.

    k-means is fitted to the image's *palette* — its distinct colours after
    binning each channel in steps of ``_QUANTUM`` — rather than to every pixel,
    so a rare colour class (a thin shallow band) weighs by its colour spread
    and is not swallowed by k-means splitting the dominant water colour; every
    pixel is then assigned to its nearest centroid.

    Args:
        pixels: ``(n, 3)`` colours.
        seed: ``random_state`` of ``KMeans``.
        n_init: k-means restarts.
    """
    from sklearn.cluster import KMeans

    x = np.asarray(pixels, dtype=float).reshape(-1, 3)
    levels = 256 // _QUANTUM
    q = np.clip(np.floor(x / _QUANTUM), 0, levels - 1).astype(np.int64)
    codes = np.unique((q[:, 0] * levels + q[:, 1]) * levels + q[:, 2])
    palette = np.column_stack([codes // (levels * levels), (codes // levels) % levels,
                               codes % levels]) * _QUANTUM + 0.5 * _QUANTUM
    k = min(3, len(palette))
    # (6-1) k-means: minimise the within-cluster squared colour distance
    km = KMeans(n_clusters=k, n_init=n_init, random_state=seed).fit(palette)
    labels = km.predict(x)
    centres = km.cluster_centers_
    # merge near-identical centroids (an image with fewer than three colours)
    groups: list[list[int]] = []
    for i in range(k):
        for g in groups:
            if np.linalg.norm(centres[i] - centres[g[0]]) < _MERGE_DISTANCE:
                g.append(i)
                break
        else:
            groups.append([i])
    blueness = [float(np.mean(centres[g, 2] - centres[g, 0])) for g in groups]
    order = np.argsort(blueness)[::-1]  # bluest first
    cls_of_group = np.empty(len(groups), dtype=np.int8)
    if len(groups) == 1:
        cls_of_group[0] = 2 if blueness[0] > 0 else 0
    else:
        cls_of_group[order[0]] = 2  # bluest: water
        cls_of_group[order[-1]] = 0  # least blue (brown): coast
        for g in order[1:-1]:
            cls_of_group[g] = 1  # in between: uncertain/shallow
    lut = np.empty(k, dtype=np.int8)
    for gi, g in enumerate(groups):
        lut[g] = cls_of_group[gi]
    return lut[labels]


def map_from_image(path: str | Path, resolution: float = 10.0,
                   origin: tuple[float, float] = (0.0, 0.0), seed: int | None = 0, *,
                   n_init: int = 4, uncertain_value: float = SHALLOW_VALUE) -> GridMap:
    """Turn an RGB map image into a :class:`GridMap` by k-means colour clustering.

    Args:
        path: PNG/JPEG (anything Pillow reads); one pixel becomes one cell.
        resolution: Metres per pixel.
        origin: South-west corner of the map, metres.
        seed: Seed of the clustering.
        n_init: k-means restarts.
        uncertain_value: Cell value of the uncertain class, in ``(0, 0.8]``.

    Raises:
        InputError: If the file is missing or not an image.
        ConfigError: If ``resolution`` or ``uncertain_value`` is out of range.
    """
    if not (math.isfinite(resolution) and resolution > 0):
        raise ConfigError("resolution", f"must be > 0 metres, got {resolution}")
    if not 0.0 < uncertain_value <= 0.8:
        raise ConfigError("uncertain_value", f"must be in (0, 0.8], got {uncertain_value}")
    rgb = read_image(path)
    classes = cluster_colours(rgb.reshape(-1, 3), seed=seed, n_init=n_init).reshape(rgb.shape[:2])
    values = np.array([0.0, uncertain_value, 1.0])[classes][::-1]
    return GridMap(values, origin=origin, resolution=resolution)
