"""What the planners know of the current: a forecast kept apart from the truth (SPEC 4).

The simulated world holds the true current. The book's vehicle does not: it
plans on the current pattern it was last given, held as it is into the
future, and corrects it with its horizontal ADCP, which profiles the water
ahead of the vehicle out to about a kilometre (book 4.1.1, 6.4). Here

* :class:`~armpa_opt.world.current.ForecastCurrent` is such a belief, a steady
  :class:`~armpa_opt.world.current.CurrentField` (the motion layer plans on it
  unchanged): the true field frozen at the last pattern update, an optional
  forecast error (one bias vector per pattern), plus a correction that
  spreads the HADCP residuals around the points they were measured at;
* :class:`Hadcp` measures the true field along the vehicle's heading, with noise;
* :class:`CurrentKnowledge` is the run's belief as it evolves: a new pattern
  replaces the forecast, a measurement that departs from the forecast by more
  than a threshold corrects it and asks for a motion re-plan.

``mode = "foresight"`` hands the planners the true field with all its future
snapshots instead, the old behaviour, kept for ablations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from armpa_opt.core.checks import check_number
from armpa_opt.core.errors import ConfigError
from armpa_opt.world.current import MAX_SAMPLES, CurrentField, ForecastCurrent

__all__ = ["MAX_SAMPLES", "CurrentKnowledge", "ForecastCurrent", "Hadcp", "Knowledge"]

Knowledge = Literal["forecast", "foresight"]
KNOWLEDGE: tuple[str, ...] = ("forecast", "foresight")

@dataclass(frozen=True)
class Hadcp:
    """Horizontal acoustic Doppler current profiler looking ahead of the vehicle.

    Attributes:
        range: Farthest bin, metres ahead (book: up to 1 km).
        bins: Number of bins, spread evenly over ``(0, range]``.
        noise: Standard deviation of each measured velocity component, m/s.
    """

    range: float = 1000.0
    bins: int = 8
    noise: float = 0.02

    def __post_init__(self) -> None:
        check_number(self.range, "hadcp_range", strict=True, unit="m")
        if not isinstance(self.bins, int) or isinstance(self.bins, bool) or self.bins < 1:
            raise ConfigError("hadcp_bins", f"must be an integer >= 1, got {self.bins!r}")
        check_number(self.noise, "hadcp_noise", unit="m/s")

    def sites(self, position: np.ndarray, heading: np.ndarray) -> np.ndarray:
        """Bin positions ``(bins, 3)`` along the unit ``heading`` from ``position``."""
        d = self.range * np.arange(1, self.bins + 1) / self.bins
        return position[None] + d[:, None] * heading[None]

    def measure(
        self, truth: CurrentField, sites: np.ndarray, t: float, rng: np.random.Generator
    ) -> np.ndarray:
        """The true current at ``sites`` at time ``t``, with measurement noise."""
        v = np.asarray(truth.sample(sites, t), dtype=float)
        return v + rng.normal(0.0, self.noise, size=v.shape) if self.noise else v


class CurrentKnowledge:
    """The run's knowledge of the current, updated as the mission goes on.

    Where the forecast comes from:

    * by default (the book's persistence), the true field frozen when a pattern is
      issued (:meth:`~armpa_opt.world.current.CurrentField.issued_pattern`: at each snapshot
      change of a piecewise field, at each data time step of a gridded one, once for
      any other field), with an optional bias per pattern;
    * with ``forecast`` (a forecast dataset of its own, e.g. an ocean model's forecast
      while the world flies in its analysis or hindcast), that field as it varies in
      time, issued once; the HADCP corrects it as it corrects the persistence.

    Args:
        truth: The true current of the world.
        mode: ``"forecast"`` (plan on the forecast) or ``"foresight"`` (on the truth).
        forecast: A forecast field of its own (None: persistence of the truth).
        hadcp: The profiler (``None``: no measurements).
        threshold: Departure (m/s, largest over the bins of a profile) of the
            measured current from the forecast that triggers a motion re-plan.
        forecast_error: Standard deviation (m/s per horizontal component) of the bias
            each new pattern is issued with.
        rng: Generator of the forecast errors.
    """

    def __init__(
        self,
        truth: CurrentField,
        *,
        mode: str = "forecast",
        hadcp: Hadcp | None = None,
        threshold: float = 0.1,
        forecast_error: float = 0.0,
        rng: np.random.Generator | None = None,
        forecast: CurrentField | None = None,
    ) -> None:
        if mode not in KNOWLEDGE:
            raise ConfigError("current_knowledge", f"must be one of {KNOWLEDGE}, got {mode!r}")
        self.truth, self.mode, self.hadcp = truth, mode, hadcp
        self.source = forecast
        self.threshold, self.forecast_error = float(threshold), float(forecast_error)
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._snapshot = -1
        self._forecast: ForecastCurrent | None = None
        self.measurements = 0
        self.pattern_updates = 0

    @property
    def foresight(self) -> bool:
        """Whether the planners are handed the true field."""
        return self.mode == "foresight"

    @property
    def field(self) -> CurrentField:
        """The current the planners plan on now."""
        if self.foresight or self._forecast is None:
            return self.truth
        return self._forecast

    def update(self, t: float) -> bool:
        """Take in the pattern in force at ``t`` if it is new; whether it was.

        In foresight mode this only reports a snapshot change of the true field.
        """
        k, start = self._pattern(float(t))
        if k == self._snapshot:
            return False
        first = self._snapshot < 0
        self._snapshot = k
        if not self.foresight:
            bias = np.zeros(3)
            if self.forecast_error:
                bias[:2] = self._rng.normal(0.0, self.forecast_error, size=2)
            own = self.source is not None
            self._forecast = ForecastCurrent(
                base=self.source if own else self.truth,
                base_time=float(start),
                bias=bias,
                length_scale=0.5 * (self.hadcp.range if self.hadcp else 1000.0),
                frozen=not own,
            )
            self.pattern_updates += 0 if first else 1
        return not first

    def _pattern(self, t: float) -> tuple[int, float]:
        """The pattern in force at ``t``: its number and the time it was issued."""
        if self.source is not None and not self.foresight:
            return 0, 0.0  # a forecast dataset of its own is issued once
        return self.truth.issued_pattern(t)

    def measure(
        self, position: np.ndarray, heading: np.ndarray, t: float, rng: np.random.Generator
    ) -> float:
        """Profile the water ahead; the departure from the forecast (m/s, 0 in foresight).

        A departure above :attr:`threshold` corrects the forecast with the profile.
        """
        if self.foresight or self.hadcp is None or self._forecast is None:
            return 0.0
        norm = float(np.linalg.norm(heading))
        if norm < 1e-9:
            return 0.0
        sites = self.hadcp.sites(np.asarray(position, dtype=float), heading / norm)
        measured = self.hadcp.measure(self.truth, sites, t, rng)
        self.measurements += 1
        departure = float(
            np.linalg.norm((measured - self._forecast.sample(sites, t))[:, :2], axis=1).max()
        )
        if departure > self.threshold:
            self._forecast = self._forecast.corrected(sites, measured, t)
        return departure
