"""What the path cost (6-14) is made of: the violation kinds, their weights Φ, the leg it reads.

The numpy reference (:mod:`armpa_opt.motion.cost`) and the compiled kernel
(:mod:`armpa_opt.motion._fastcost`) both compute the cost of a :class:`CostedLeg`;
:class:`~armpa_opt.motion.problem.LegProblem` is one, and its ``cost`` method
chooses between them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from armpa_opt.core.errors import ConfigError

if TYPE_CHECKING:
    import numpy as np

    from armpa_opt.motion.spline import SplineBasis
    from armpa_opt.world.current import CurrentField
    from armpa_opt.world.grid import GridMap
    from armpa_opt.world.obstacles import ObstacleSet
    from armpa_opt.world.vehicle import Vehicle

VIOLATION_KINDS = (
    "depth", "surge", "sway", "yaw_rate", "coast", "obstacle", "ground_speed", "pitch",
)
"""Kinds of constraint violation reported for every path."""


@dataclass(frozen=True, kw_only=True)
class PenaltyWeights:
    """Penalty weights Φ of (6-14), per unit of each violation measure.

    Each penalty is ``T_ref · Φ_k · violation_k`` with ``T_ref`` the straight
    leg's still-water time (or length for the length objective), so the same
    weights serve legs of any size. Units of the violations are given in
    :mod:`armpa_opt.motion.cost`.
    """

    depth: float = 1.0
    surge: float = 100.0
    sway: float = 100.0
    yaw_rate: float = 1000.0
    coast: float = 20.0
    obstacle: float = 20.0
    ground_speed: float = 50.0
    pitch: float = 100.0

    def __post_init__(self) -> None:
        for name, value in self.as_dict().items():
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"weights.{name}", f"must be a finite number >= 0, got {value}")

    def as_dict(self) -> dict[str, float]:
        """Weights by violation kind."""
        return {k: float(getattr(self, k)) for k in VIOLATION_KINDS}


class CostedLeg(Protocol):
    """What the path cost reads of a leg (a :class:`~armpa_opt.motion.problem.LegProblem`)."""

    start: np.ndarray
    goal: np.ndarray
    current: CurrentField
    grid: GridMap | None
    obstacles: ObstacleSet
    vehicle: Vehicle
    basis: SplineBasis
    kinematics: str
    objective: str
    weights: PenaltyWeights
    coast_margin: float
    obstacle_margin: float
    t0: float

    @property
    def speed(self) -> float: ...  # noqa: D102

    @property
    def reference(self) -> float: ...  # noqa: D102

    def sample(self, X: np.ndarray) -> np.ndarray: ...  # noqa: D102
