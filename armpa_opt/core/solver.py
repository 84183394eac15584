"""The one solver contract of both layers, and the timer it uses.

Every solver — mission or motion, metaheuristic, exact or local — is a
configuration now and a run later::

    solver = REGISTRY.get("de")(pop_size=40)          # bad settings: ConfigError here
    result = solver.solve(problem, seed=1, time_limit=5.0, warm_start=previous)

:meth:`Solver.solve` owns what every solver shares: the problem check, the
time-limit check, the backend's availability, the random generator, the
timing (wall and thread CPU time, so concurrent planners report their own
CPU) and the error policy. Errors a user causes (bad problem, bad warm start,
missing backend) raise the toolkit's own exceptions before the run; a failure
of the backend itself (its own exception types, :attr:`Solver.backend_errors`)
becomes a result with :attr:`~armpa_opt.core.result.Status.ERROR` and the
message. Anything else is a bug and propagates.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields, replace
from typing import Any, ClassVar

from armpa_opt.core.errors import ConfigError, SolverUnavailableError
from armpa_opt.core.result import SolveResult, SolverStats, Status
from armpa_opt.core.rng import check_seed
from armpa_opt.core.threads import offloaded_cpu


class Timer:
    """Wall time and CPU time of the calling thread over a block (``with Timer() as t``).

    Thread CPU time (not process time) keeps two planners running side by side
    in one process — the concurrent Synchron mode — from charging each other;
    the CPU time our own helper threads spend for the calling thread
    (:func:`armpa_opt.core.threads.run_chunks`) is added. A backend that
    computes in threads of its own (CP-SAT with several workers) is charged
    only for the calling thread; its wall time is exact.
    """

    def __enter__(self) -> Timer:
        self._w0, self._c0 = time.perf_counter(), time.thread_time() + offloaded_cpu()
        self.wall = self.cpu = 0.0
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall = time.perf_counter() - self._w0
        self.cpu = time.thread_time() + offloaded_cpu() - self._c0

    def elapsed(self) -> float:
        """Wall seconds since entering (usable inside the block)."""
        return time.perf_counter() - self._w0


@dataclass(frozen=True, kw_only=True)
class SolverConfig:
    """Base of every solver's frozen, keyword-only configuration."""


class Solver:
    """A solver: a configuration now, a problem, budget, seed and warm start at ``solve()``.

    Subclasses declare their capabilities as class attributes; registries, the
    CLI, the conformance suite and the studies derive their lists from them.
    A layer's base class implements :meth:`prepare`, :meth:`prepare_warm_start`,
    :meth:`run` and :meth:`error_result`; concrete solvers implement the
    layer's ``_solve``.
    """

    name: ClassVar[str] = ""
    """Registry name, set once by :meth:`armpa_opt.core.registry.Registry.register`."""
    layer: ClassVar[str] = ""
    exact: ClassVar[bool] = False
    """Proves optimality (or reports a bound and gap)."""
    stochastic: ClassVar[bool] = True
    """Uses the seed: same seed, same result; other seeds may differ."""
    objectives: ClassVar[tuple[str, ...]] = ()
    supports_warm_start: ClassVar[bool] = False
    """Uses a warm start (others accept and ignore it)."""
    honours_time_limit: ClassVar[bool] = True
    """Stops within a small margin of ``time_limit``."""
    requires: ClassVar[tuple[str, ...]] = ()
    """Importable modules the backend needs (checked before a run)."""
    backend_errors: ClassVar[tuple[type[Exception], ...]] = ()
    """The backend's own exception types that become an ERROR status."""
    Config: ClassVar[type[SolverConfig]] = SolverConfig

    def __init__(self, config: SolverConfig | None = None, **overrides: Any):
        known = self.setting_names()
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ConfigError(
                unknown[0],
                f"not a setting of solver {self.name!r}; known: {', '.join(sorted(known))}",
            )
        try:
            config = self.Config(**overrides) if config is None else replace(config, **overrides)
        except TypeError as exc:
            raise ConfigError("settings", f"solver {self.name!r}: {exc}") from None
        self.config = config

    @classmethod
    def setting_names(cls) -> set[str]:
        """Names accepted as keyword settings by the constructor."""
        return {f.name for f in fields(cls.Config)}

    @classmethod
    def check_available(cls) -> None:
        """Raise :class:`SolverUnavailableError` if a required module is missing."""
        import importlib.util

        missing = [m for m in cls.requires if importlib.util.find_spec(m) is None]
        if missing:
            raise SolverUnavailableError(
                f"solver {cls.name!r} needs {', '.join(missing)}; install it with pip"
            )

    # ------------------------------------------------------------------ the run
    def solve(
        self,
        problem: Any,
        *,
        seed: int | None = None,
        time_limit: float | None = None,
        warm_start: Any = None,
    ) -> SolveResult:
        """Solve ``problem``.

        Args:
            problem: The layer's problem (a mission problem or network, a leg problem).
            seed: Seed of every random choice (``None``: fresh entropy).
            time_limit: Wall-clock limit in seconds, or ``None``.
            warm_start: A solution to start from (a route, a path or decision
                vector); solvers without :attr:`supports_warm_start` ignore it.

        Returns:
            The immutable result; its stats carry this run's wall and thread CPU time.

        Raises:
            ConfigError: A bad time limit or seed, or an objective the solver lacks.
            InputError: A malformed problem or warm start.
            SolverUnavailableError: A required backend is not installed.
        """
        problem = self.prepare(problem)
        if time_limit is not None and not (
            isinstance(time_limit, int | float) and math.isfinite(time_limit) and time_limit > 0
        ):
            raise ConfigError("time_limit", f"must be > 0 seconds, got {time_limit!r}")
        check_seed(seed, optional=True)
        self.check_available()
        warm = None if warm_start is None else self.prepare_warm_start(problem, warm_start)
        with Timer() as timer:
            try:
                result = self.run(problem, seed=seed, time_limit=time_limit, warm_start=warm,
                                  timer=timer)
            except self.backend_errors as exc:
                result = self.error_result(problem, f"{type(exc).__name__}: {exc}")
        return replace(result, solver=self.name,
                       stats=replace(result.stats, wall_time=timer.wall, cpu_time=timer.cpu))

    def prepare(self, problem: Any) -> Any:
        """Check (and coerce) the problem before a run; the layer's base overrides it."""
        return problem

    def prepare_warm_start(self, problem: Any, warm_start: Any) -> Any:
        """Check a warm start against the problem; the layer's base overrides it."""
        return warm_start

    def run(self, problem: Any, *, seed: int | None, time_limit: float | None,
            warm_start: Any, timer: Timer) -> SolveResult:
        """One run on a checked problem (the layer's base implements it)."""
        raise NotImplementedError

    def error_result(self, problem: Any, message: str) -> SolveResult:
        """The result of a run whose backend failed."""
        return SolveResult(solver=self.name, status=Status.ERROR, message=message,
                           stats=SolverStats())

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config})"
