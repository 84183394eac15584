"""Named random streams of a simulated mission, all derived from one root seed.

Every draw of a run comes from ``SeedSequence(root, spawn_key=(stream, index))``:
the stream says what the draw is for and the index which plan or leg it belongs
to, so a leg's obstacles do not change when, say, the mission planner draws
more numbers, and any leg can be re-run alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from armpa_opt.core.rng import derive_seed


class Stream(IntEnum):
    """What a seed is drawn for (the value is the first element of the spawn key)."""

    MISSION = 0
    """The mission planner's seed of the index-th mission plan."""
    FLIGHT = 1
    """Sonar and HADCP noise and re-plan seeds while the index-th leg is flown."""
    OBSTACLES = 2
    """The true obstacles met on the index-th leg."""
    SENSING = 3
    """The sonar reading the index-th leg's initial path is planned from."""
    MOTION = 4
    """The motion planner's seed of the index-th leg's initial path."""
    ALTERNATIVE = 5
    """The DE re-plan of the index-th leg when its initial path crosses what is sensed."""
    FORECAST = 6
    """The forecast errors of the current patterns (index 0: the run's)."""


@dataclass(frozen=True)
class SeedStreams:
    """The seeds of one run.

    Attributes:
        root: Root seed of the run (``None``: fresh entropy, a non-reproducible run).
    """

    root: int | None

    def seed(self, stream: Stream, index: int, attempt: int = 0) -> int:
        """Independent 32-bit seed of the ``index``-th draw of ``stream``.

        ``attempt > 0`` gives the seeds of a leg planned again (``leg_retries``); attempt 0
        is the first, with the seed it always had.
        """
        key = (int(stream), index) if attempt == 0 else (int(stream), index, attempt)
        return derive_seed(self.root, key)
