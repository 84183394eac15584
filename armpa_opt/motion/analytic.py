"""Closed-form ground truth for the motion layer (SPEC 3.6).

* Uniform current: the straight line is optimal and its time solves
  ``|d − c T| = V T``.
* Linear shear ``u = k·y`` (Zermelo's problem): the optimal heading obeys
  ``tan θ(t) = tan θ0 − k t`` with ``V sec θ + k y`` constant along the path,
  and a leg from ``(0, 0)`` to ``(D, 0)`` is symmetric (``θf = −θ0``), so
  ``T = 2 tan θ0 / k`` with ``θ0`` fixed by the along-track distance.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from armpa_opt.core.errors import InputError


def uniform_current_time(displacement: object, current: object, speed: float) -> float:
    """Straight-line time of a displacement ``d`` in a uniform current ``c`` at speed ``V``.

    ``T = [−d·c + sqrt((d·c)² + (V² − |c|²)|d|²)] / (V² − |c|²)``.

    Raises:
        InputError: If the current is at least as fast as the vehicle.
    """
    d = np.asarray(displacement, dtype=float)
    c = np.asarray(current, dtype=float)
    a = speed**2 - float(c @ c)
    if a <= 0:
        raise InputError("current at least as fast as the vehicle: no closed form")
    dc = float(d @ c)
    return (-dc + math.sqrt(dc**2 + a * float(d @ d))) / a


def _shear_distance(theta0: float, speed: float, k: float) -> float:
    """Along-x distance covered by the symmetric Zermelo arc with initial heading ``θ0``.

    From ``y = V (sec θ0 − sec θ) / k`` and ``dt = −sec²θ dθ / k``,
    ``D = (V / k) [ln(sec θ0 + tan θ0) + sec θ0 tan θ0]``.
    """
    sec, tan = 1.0 / math.cos(theta0), math.tan(theta0)
    return speed / k * (math.log(sec + tan) + sec * tan)


def zermelo_shear_time(speed: float, distance: float, k: float) -> tuple[float, float]:
    """Optimal time of a leg ``(0, 0) → (D, 0)`` in the shear ``u = k·y`` (``k > 0``).

    Args:
        speed: Water-referenced speed ``V``.
        distance: Leg length ``D`` along x (positive).
        k: Shear rate (1/s), positive: the vehicle swings into ``y > 0``.

    Returns:
        ``(T*, θ0)``: the optimal time and the initial heading (rad from east).
    """
    if not (speed > 0 and distance > 0 and k > 0):
        raise InputError("zermelo_shear_time needs speed, distance and k > 0")
    hi = 0.5 * math.pi - 1e-6
    while _shear_distance(hi, speed, k) < distance:  # pragma: no cover - extreme shears
        raise InputError("no symmetric Zermelo arc reaches the goal")
    theta0 = brentq(lambda th: _shear_distance(th, speed, k) - distance, 1e-9, hi, xtol=1e-14)
    return 2.0 * math.tan(theta0) / k, theta0
