"""Base class of solvers and the timing helper they share."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, ClassVar

from armpa_opt.core.errors import ConfigError, SolverUnavailableError


class Timer:
    """Measures wall and process CPU time of a block (``with Timer() as t``)."""

    def __enter__(self) -> Timer:
        self._w0, self._c0 = time.perf_counter(), time.process_time()
        self.wall = self.cpu = 0.0
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall = time.perf_counter() - self._w0
        self.cpu = time.process_time() - self._c0

    def elapsed(self) -> float:
        """Wall seconds since entering (usable inside the block)."""
        return time.perf_counter() - self._w0


@dataclass(frozen=True, kw_only=True)
class SolverConfig:
    """Base of every solver's frozen, keyword-only configuration."""


class Solver:
    """A solver: a configuration now, a problem, budget and seed at ``solve()``.

    Subclasses declare their capabilities as class attributes; registries and
    the CLI derive their lists from them.
    """

    name: ClassVar[str] = ""
    layer: ClassVar[str] = ""
    exact: ClassVar[bool] = False
    stochastic: ClassVar[bool] = True
    objectives: ClassVar[tuple[str, ...]] = ()
    requires: ClassVar[tuple[str, ...]] = ()
    Config: ClassVar[type[SolverConfig]] = SolverConfig

    def __init__(self, config: SolverConfig | None = None, **overrides: Any):
        from dataclasses import fields, replace

        known = {f.name for f in fields(self.Config)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ConfigError(
                unknown[0],
                f"not a setting of solver {self.name!r}; known: {', '.join(sorted(known))}",
            )
        config = self.Config(**overrides) if config is None else replace(config, **overrides)
        self.config = config

    @classmethod
    def check_available(cls) -> None:
        """Raise :class:`SolverUnavailableError` if a required module is missing."""
        import importlib.util

        missing = [m for m in cls.requires if importlib.util.find_spec(m) is None]
        if missing:
            raise SolverUnavailableError(
                f"solver {cls.name!r} needs {', '.join(missing)}; install it with pip"
            )

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config})"
