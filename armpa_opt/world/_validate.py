"""Input checks shared by the world modules (finite coordinates, array shapes)."""

from __future__ import annotations

import numpy as np

from armpa_opt.core.errors import InputError


def as_points(points: object, dim: int, name: str) -> np.ndarray:
    """Return ``points`` as a float array of shape ``(..., dim)`` with finite entries.

    Args:
        points: Array-like coordinates.
        dim: Required size of the last axis (2 for x-y, 3 for x-y-z).
        name: Argument name used in error messages.

    Raises:
        InputError: If the shape is wrong or an entry is NaN or infinite.
    """
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: not a numeric array ({exc})") from None
    if arr.ndim == 0 or arr.shape[-1] != dim:
        raise InputError(f"{name}: expected an array of shape (..., {dim}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains NaN or infinite coordinates")
    return arr


def as_times(t: object, shape: tuple[int, ...], name: str = "t") -> np.ndarray:
    """Return times ``t`` broadcast to ``shape``, checking they are finite.

    Args:
        t: Scalar or array of times in seconds.
        shape: Target shape (the points' leading shape).
        name: Argument name used in error messages.

    Raises:
        InputError: If ``t`` is not finite or cannot be broadcast to ``shape``.
    """
    try:
        arr = np.asarray(t, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: not a numeric time ({exc})") from None
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains NaN or infinite times")
    try:
        return np.broadcast_to(arr, shape)
    except ValueError:
        raise InputError(
            f"{name}: shape {arr.shape} does not broadcast to the points' shape {shape}"
        ) from None
