"""Vehicle limits (REMUS-100 by default; book 4.1.1, 6.4, 7.3.1).

Angles are degrees at this configuration boundary and radians inside the code:
``yaw_rate_max_deg`` is what a TOML file sets, :attr:`Vehicle.yaw_rate_max`
(rad/s) is what the planners read.
"""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field, model_validator


class Vehicle(BaseModel):
    """Kinematic limits of the AUV, validated and immutable.

    Attributes:
        name: Label of the vehicle.
        speed: Water-referenced cruise speed |υ| in m/s.
        u_max: Largest surge speed in m/s.
        sway_max: Largest sway speed magnitude in m/s.
        yaw_rate_max_deg: Largest yaw rate magnitude in degrees per second.
        pitch_max_deg: Largest pitch magnitude |θ| of the track in degrees (7-1); the book
            states the limit without a value, 30° is our choice for a REMUS-100.
        depth_min: Shallowest allowed depth in metres.
        depth_max: Deepest allowed depth in metres.
        range: Endurance as distance through the water in metres.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str = "REMUS-100"
    speed: float = Field(2.5, gt=0.0, le=10.0, description="cruise speed |υ|, m/s")
    u_max: float = Field(2.7, gt=0.0, description="surge limit, m/s (inf: none)")
    sway_max: float = Field(0.5, ge=0.0, description="sway limit, m/s (inf: none)")
    yaw_rate_max_deg: float = Field(
        17.0, gt=0.0, description="yaw-rate limit, deg/s (inf: none)"
    )
    pitch_max_deg: float = Field(
        30.0, gt=0.0, description="pitch limit |θ|, deg (inf: none)"
    )
    depth_min: float = Field(0.0, ge=0.0, le=6000.0, description="shallowest depth, m")
    depth_max: float = Field(100.0, gt=0.0, le=6000.0, description="deepest depth, m")
    range: float = Field(55_000.0, gt=0.0, description="endurance distance, m")

    @model_validator(mode="after")
    def _consistent(self) -> Vehicle:
        if self.depth_max <= self.depth_min:
            raise ValueError(
                f"depth_max ({self.depth_max}) must be greater than depth_min ({self.depth_min})"
            )
        # a limit is either finite and physical or inf (no limit: a point vehicle)
        for name, top in (("u_max", 10.0), ("sway_max", 5.0), ("yaw_rate_max_deg", 180.0),
                          ("pitch_max_deg", 90.0)):
            value = getattr(self, name)
            if math.isfinite(value) and value > top:
                raise ValueError(f"{name} must be at most {top:g} (or inf for no limit), "
                                 f"got {value:g}")
        if self.u_max < self.speed:
            raise ValueError(f"u_max ({self.u_max}) must be at least speed ({self.speed})")
        return self

    @classmethod
    def point(cls, speed: float = 2.5, depth_min: float = 0.0, depth_max: float = 100.0
              ) -> Vehicle:
        """A point vehicle with no surge, sway or yaw-rate limit (Zermelo benchmarks)."""
        return cls(name="point", speed=speed, u_max=math.inf, sway_max=math.inf,
                   yaw_rate_max_deg=math.inf, pitch_max_deg=math.inf, depth_min=depth_min,
                   depth_max=depth_max)

    @property
    def yaw_rate_max(self) -> float:
        """Largest yaw rate magnitude in rad/s."""
        return math.radians(self.yaw_rate_max_deg)

    @property
    def pitch_max(self) -> float:
        """Largest pitch magnitude in rad."""
        return math.radians(self.pitch_max_deg)

    @property
    def endurance(self) -> float:
        """Seconds of travel at cruise speed (``range / speed``)."""
        return self.range / self.speed


REMUS_100 = Vehicle()
"""The book's vehicle with its published limits."""
