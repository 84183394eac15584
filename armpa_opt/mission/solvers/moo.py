"""Multi-objective mission planners from pymoo: NSGA-II and NSGA-III (SPEC 2.5).

Same key-vector encoding as the book's metaheuristics, evaluated a population
at a time (``Problem(elementwise=False)``). Objectives, both minimised:

* ``f1 = -W_R`` (maximise the route weight),
* ``f2 = |T_R - T_nabla| / T_nabla`` (maximise the use of the available time),

subject to ``g = (T_R - T_nabla) / T_nabla <= 0``. The result's ``extra["pareto"]``
lists the final non-dominated routes; ``solution`` is the one of least C_R (5-5)
(or of largest W_R with ``select="weight"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.core.rng import as_generator
from armpa_opt.core.solver import SolverConfig, Timer
from armpa_opt.mission.decode import encode, routes_from_batch
from armpa_opt.mission.evaluate import route_metrics
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.base import REGISTRY, MissionSolver, Routes, route_result


@dataclass(frozen=True, kw_only=True)
class MOOConfig(SolverConfig):
    """Settings of the pymoo planners.

    Attributes:
        pop_size: Population size (book: 70).
        iterations: Generations after the initial one (book: 100).
        feasible_init: Start from routes within T_nabla where possible.
        select: Which Pareto point becomes ``solution``: ``"objective"`` (the
            problem's own: largest W_R for orienteering, least C_R for the book
            objective), ``"cost"`` (least C_R) or ``"weight"`` (largest W_R).
        partitions: NSGA-III reference-direction partitions (Das-Dennis, 2 objectives).
    """

    pop_size: int = 70
    iterations: int = 100
    feasible_init: bool = True
    select: str = "objective"
    partitions: int = 12

    def __post_init__(self) -> None:
        for name, low in (("pop_size", 4), ("iterations", 1), ("partitions", 1)):
            v = getattr(self, name)
            if not isinstance(v, int) or v < low:
                raise ConfigError(name, f"must be an integer >= {low}, got {v!r}")
        if self.select not in ("objective", "cost", "weight"):
            raise ConfigError(
                "select", f"must be 'objective', 'cost' or 'weight', got {self.select!r}"
            )


def _pymoo_problem(problem: MissionProblem):
    from pymoo.core.problem import Problem

    budget = problem.network.budget

    class _KeyProblem(Problem):
        def __init__(self) -> None:
            super().__init__(
                n_var=problem.n_var,
                n_obj=2,
                n_ieq_constr=1,
                xl=problem.lower,
                xu=problem.upper,
                elementwise=False,
            )

        def _evaluate(self, X, out, *args, **kwargs):  # noqa: ANN001
            m, _, _ = problem.evaluate(X)
            t = m["route_time"]
            out["F"] = np.column_stack([-m["weight"], np.abs(t - budget) / budget])
            out["G"] = ((t - budget) / budget)[:, None]

    return _KeyProblem()


class _PymooSolver(MissionSolver):
    exact: ClassVar[bool] = False
    supports_warm_start: ClassVar[bool] = True
    stochastic: ClassVar[bool] = True
    requires: ClassVar[tuple[str, ...]] = ("pymoo",)
    Config = MOOConfig

    def _algorithm(self, sampling: np.ndarray | None):
        raise NotImplementedError

    def _solve(self, problem: MissionProblem, *, seed: int | None, time_limit: float | None,
               timer: Timer, warm_start: Routes = ()) -> SolveResult:
        cfg: MOOConfig = self.config  # type: ignore[assignment]
        rng = as_generator(seed)
        init = problem.initial_keys(cfg.pop_size, rng) if cfg.feasible_init else None
        if warm_start:
            seeds = np.array([encode(problem.network, r, rng) for r in warm_start])
            init = seeds if init is None else np.vstack([seeds, init])[: cfg.pop_size]
        algorithm = self._algorithm(init)
        algorithm.setup(
            _pymoo_problem(problem),
            termination=("n_gen", cfg.iterations + 1),
            seed=int(rng.integers(2**31 - 1)),
            verbose=False,
        )
        history: list[float] = []
        stopped = "iterations"
        while algorithm.has_next():
            algorithm.next()
            F = algorithm.opt.get("F")
            cv = algorithm.opt.get("CV").ravel()
            history.append(float(-F[cv <= 0, 0].min()) if np.any(cv <= 0) else math.nan)
            if time_limit is not None and timer.elapsed() >= time_limit:
                stopped = "time_limit"
                break
        front_x = algorithm.opt.get("X")
        _, routes_arr, lengths = problem.evaluate(front_x)
        routes = list(dict.fromkeys(routes_from_batch(routes_arr, lengths)))
        pareto = []
        for r in routes:
            m = route_metrics(problem.network, r, problem.phi)
            pareto.append(
                {"route": r, **{k: m[k] for k in ("weight", "route_time", "cost", "feasible")}}
            )
        feasible = [p for p in pareto if p["feasible"]] or pareto
        select = cfg.select
        if select == "objective":
            select = "weight" if problem.objective == "orienteering" else "cost"
        if select == "cost":
            chosen = min(feasible, key=lambda p: (p["cost"], -p["weight"]))
        else:
            chosen = max(feasible, key=lambda p: (p["weight"], p["route_time"]))
        result = route_result(
            self.name,
            problem,
            chosen["route"],
            iterations=max(algorithm.n_gen - 1, 0),
            evaluations=int(algorithm.evaluator.n_eval),
            history=history,
            message=f"stopped on {stopped}",
            extra={"pareto": pareto},
        )
        if stopped == "time_limit" and result.status is Status.FEASIBLE:
            from dataclasses import replace

            result = replace(result, status=Status.TIME_LIMIT)
        return result


@REGISTRY.register("nsga2")
class NSGA2Solver(_PymooSolver):
    """pymoo NSGA-II on (max W_R, use of T_nabla) with T_R <= T_nabla as a constraint."""


    def _algorithm(self, sampling: np.ndarray | None):
        from pymoo.algorithms.moo.nsga2 import NSGA2

        cfg: MOOConfig = self.config  # type: ignore[assignment]
        kwargs = {} if sampling is None else {"sampling": sampling}
        return NSGA2(pop_size=cfg.pop_size, eliminate_duplicates=True, **kwargs)


@REGISTRY.register("nsga3")
class NSGA3Solver(_PymooSolver):
    """pymoo NSGA-III (Das-Dennis reference directions) on the same two objectives."""


    def _algorithm(self, sampling: np.ndarray | None):
        from pymoo.algorithms.moo.nsga3 import NSGA3
        from pymoo.util.ref_dirs import get_reference_directions

        cfg: MOOConfig = self.config  # type: ignore[assignment]
        ref = get_reference_directions("das-dennis", 2, n_partitions=cfg.partitions)
        kwargs = {} if sampling is None else {"sampling": sampling}
        return NSGA3(
            ref_dirs=ref, pop_size=max(cfg.pop_size, len(ref)), eliminate_duplicates=True, **kwargs
        )
