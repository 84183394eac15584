"""Mission-layer cells: a generated network or an orienteering instance, one solver."""

from __future__ import annotations

import math
from dataclasses import fields, replace
from typing import Any

from armpa_opt.core.rng import derive_seed
from armpa_opt.studies.tasks.base import (
    TASKS,
    CellInput,
    Expander,
    StudyTask,
    check_levels,
    check_solver_names,
    check_solver_task,
    expand_level,
    levels,
    metric_row,
    solve_cell,
    solver_factors,
    solver_name,
)

SOLVE_METRICS = {
    "solve_status": "the solver's status (optimal, feasible, ...)",
    "objective_value": "objective the solver optimised (W_R or C_R)",
    "bound": "proven bound (exact solvers)",
    "gap": "the solver's own optimality gap",
    "weight": "collected weight W_R",
    "tasks": "tasks done",
    "route_time": "route time T_R, s",
    "budget": "available time T_nabla, s",
    "remaining": "T_nabla - T_R, s",
    "penalty": "budget penalty Lambda_R of (5-5)",
    "cost": "mission cost C_R of (5-5)",
    "nodes": "waypoints on the route",
    "feasible": "route within T_nabla",
    "wall_time": "solver wall time, s",
    "cpu_time": "solver CPU time, s",
    "iterations": "iterations",
    "evaluations": "objective evaluations",
    "history": "best objective per iteration (list)",
    "pareto": "multi-objective solvers: the final non-dominated routes' W_R and T_R (list)",
}


def _mission_problem(network: Any, objective: str, phi: Any = None) -> Any:
    from armpa_opt.mission.problem import MissionProblem

    if phi is None:
        return MissionProblem(network, objective=objective)
    return MissionProblem(network, objective=objective, phi=phi)


def _solve(cell: CellInput, form: Any, solver: str, problem: Any, seed: int, instance: str,
           time_limit: float | None) -> dict[str, Any]:
    """One mission solve as its ``--json`` row (:func:`solve_row`), with its route.

    Args:
        cell: The cell.
        form: The cell's mission formulation (its options for the solver).
        solver: The solver level (``NAME`` or ``NAME@LABEL``).
        problem: The mission problem.
        seed: The solver's seed.
        instance: The row's ``instance``.
        time_limit: Wall-clock limit of the solve, s.

    Returns:
        The row, with ``route``, ``history`` and, of a multi-objective solver, ``pareto``.
    """
    from armpa_opt.mission.solvers import REGISTRY

    result, row = solve_cell(cell, REGISTRY, solver, problem, layer="mission",
                             instance=instance, seed=seed, time_limit=time_limit,
                             base=form.solvers.get(solver_name(solver), {}),
                             problem_facts={"objective": problem.objective,
                                            "budget": problem.network.budget})
    row["route"] = list(result.solution) if result.solution is not None else None
    row["history"] = list(result.stats.history)
    if "pareto" in result.extra:  # the multi-objective solvers' final non-dominated routes
        row["pareto"] = [{"weight": p["weight"], "route_time": p["route_time"],
                          "feasible": p["feasible"]} for p in result.extra["pareto"]]
    return row


def shortfall(objective: float, reference: float, sense: str) -> float:
    """Relative distance of ``objective`` from ``reference`` in the worse direction."""
    if not (math.isfinite(objective) and math.isfinite(reference)):
        return math.nan
    diff = reference - objective if sense == "max" else objective - reference
    return diff / max(abs(reference), 1e-9)


def _formulation(path: Any) -> Any:
    from armpa_opt.mission.config import load_formulation

    return load_formulation(path)


def _formulation_of(cell: CellInput) -> Any:
    from armpa_opt.core.resources import formulation_path
    from armpa_opt.mission.config import MissionFormulation

    if cell.formulation is None:
        return MissionFormulation()
    return _formulation(formulation_path(cell.formulation, option="formulation"))


def _check_common(spec: Any, task: type[StudyTask]) -> None:
    from armpa_opt.mission.solvers import REGISTRY

    check_solver_task(spec, task, REGISTRY, loader=_formulation, variants=True)
    check_solver_names(spec, "reference", REGISTRY)
    check_levels(spec, "objective", lambda objective: objective in ("orienteering", "book"),
                 lambda objective: f"must be 'orienteering' or 'book', got {objective!r}")


def _solve_orienteering(cell: CellInput, network: Any, instance: str) -> dict[str, Any]:
    """The cell's ``solver`` on a given orienteering network (a built-in set, corpus or OPLib).

    Args:
        cell: The cell.
        network: The network to plan on.
        instance: The row's ``instance``.

    Returns:
        The solve's row (:func:`_solve`), its seed derived from the cell's.
    """
    problem = _mission_problem(network, "orienteering")
    return _solve(cell, _formulation_of(cell), cell.param("solver"), problem,
                  derive_seed(cell.seed), instance, cell.param("time_limit"))


@TASKS.register("mission_solve")
class MissionSolve(StudyTask):
    """Generate a network from the cell seed and plan a route on it (book ch. 5).

    With ``reference`` (e.g. ``milp-cpsat``) the reference solver plans the same
    network in the same cell and ``gap_to_reference`` is the solver's shortfall.
    """

    factors = {
        **solver_factors("mission"),
        "n_nodes": "waypoints k",
        "budget": "T_nabla, s",
        "n_tasks": "task pool size",
        "objective": "orienteering (max W_R) or book (min C_R)",
        "reference": "a solver run on the same network for gap_to_reference",
        "reference_time_limit": "wall-clock limit of the reference solve, s",
    }
    required = ("solver",)
    metrics = {
        **SOLVE_METRICS,
        "network_nodes": "waypoints k of the network",
        "network_edges": "edges of the network",
        "reference_objective": "the reference solver's objective",
        "reference_status": "the reference solver's status",
        "reference_cpu_time": "the reference solver's CPU time, s",
        "gap_to_reference": "relative shortfall from the reference's objective",
    }

    @classmethod
    def check(cls, spec: Any) -> None:
        _check_common(spec, cls)

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        from armpa_opt.core.rng import spawn_seeds
        from armpa_opt.mission.generate import NetworkConfig, default_mission_map
        from armpa_opt.mission.generate import generate_network as draw

        form = _formulation_of(cell)
        net_seed, solver_seed = spawn_seeds(cell.seed, 2)
        known = {f.name for f in fields(NetworkConfig)}
        over = {k: cell.param(k) for k in ("n_nodes", "budget", "n_tasks")
                if cell.param(k) is not None and k in known}
        config = replace(form.network, **over)
        network = draw(default_mission_map(), seed=net_seed, config=config)
        objective = cell.param("objective", form.objective)
        problem = _mission_problem(network, objective, form.phi)
        instance = f"generated:k={network.n_nodes},seed={net_seed}"
        row = _solve(cell, form, cell.param("solver"), problem, solver_seed, instance,
                     cell.param("time_limit"))
        row.update(network_nodes=network.n_nodes, network_edges=network.n_edges)
        reference = cell.param("reference")
        if reference and reference != "none":
            ref = _solve(cell, form, reference, problem, solver_seed, instance,
                         cell.param("reference_time_limit"))
            row.update(
                reference_objective=ref["objective_value"],
                reference_status=ref["status"],
                reference_cpu_time=ref["cpu_time"],
                gap_to_reference=shortfall(row["objective_value"], ref["objective_value"],
                                           ref["sense"]),
            )
        return metric_row(row)


def _budget_level(b: Any) -> bool:
    """Whether ``b`` is a budget level: ``'optima'`` or a finite number of seconds > 0."""
    return b == "optima" or (isinstance(b, int | float) and not isinstance(b, bool)
                             and math.isfinite(b) and b > 0)


@TASKS.register("orienteering")
class Orienteering(StudyTask):
    """A built-in orienteering set (Tsiligirides, Chao) at one budget, one solver.

    ``budget = ["optima"]`` expands to every budget with a published optimum.
    """

    factors = {
        "instance": "built-in set name (armpa_opt.mission.io.list_builtin_orienteering)",
        "budget": "Tmax, or 'optima' for every budget with a known optimum",
        **solver_factors("mission"),
    }
    required = ("instance", "solver")
    metrics = {
        **SOLVE_METRICS,
        "score": "collected score",
        "optimum": "published optimal score at this budget (null if unknown)",
        "gap_to_optimum": "(optimum - score) / optimum",
    }

    @classmethod
    def check(cls, spec: Any) -> None:
        from armpa_opt.mission.io import list_builtin_orienteering

        _check_common(spec, cls)
        known = list_builtin_orienteering()
        check_levels(spec, "instance", lambda name: name in known,
                     lambda name: f"unknown built-in orienteering set {name!r}; built-in: "
                                  f"{', '.join(known)}")
        check_levels(spec, "budget", _budget_level,
                     lambda b: f"must be a number of seconds > 0 or 'optima', got {b!r}")

    @classmethod
    def expander(cls, spec: Any) -> Expander:
        from armpa_opt.mission.io import builtin_optima

        return expand_level("budget", "optima",
                            lambda factors: sorted(builtin_optima(factors["instance"])))

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        from armpa_opt.mission.io import builtin_optima, builtin_orienteering, load_orienteering

        name = cell.param("instance")
        budget = cell.param("budget")
        budget = None if budget is None else float(budget)
        network = load_orienteering(builtin_orienteering(name), budget=budget)
        row = _solve_orienteering(cell, network, f"orienteering:{name}")
        optimum = builtin_optima(name).get(network.budget)
        score = row["objective_value"]
        row.update(score=score, optimum=optimum,
                   gap_to_optimum=math.nan if optimum is None else
                   shortfall(score, optimum, "max"))
        return metric_row(row)


@TASKS.register("mission_corpus")
class MissionCorpus(StudyTask):
    """An instance of the binding-budget corpus (:mod:`armpa_opt.mission.corpus`), one solver.

    Every corpus instance has an optimum proven by CP-SAT when the corpus was built;
    ``instance = ["all"]`` expands to all of them. ``gap_to_optimum`` is
    ``(optimum - W_R) / optimum`` (a solve without a route collects 0).
    """

    factors = {
        "corpus": ("bundled corpus: binding (default), fresh, holdout, whitsunday, unseen, "
                   "sealed, blind or untouched"),
        "instance": "corpus instance name (k<nodes>-b<group>), or 'all'",
        **solver_factors("mission", variants=True),
    }
    required = ("instance", "solver")
    metrics = {
        **SOLVE_METRICS,
        "group": "budget group: 25%, 50%, 75% of T_full, or T=14400",
        "n_nodes": "waypoints k of the network",
        "optimum": "proven optimal W_R",
        "gap_to_optimum": "(optimum - W_R) / optimum",
    }

    @classmethod
    def check(cls, spec: Any) -> None:
        from armpa_opt.mission.corpus import CORPORA, corpus_path, load_corpus

        _check_common(spec, cls)
        check_levels(spec, "corpus", lambda name: name in CORPORA,
                     lambda name: f"unknown corpus {name!r}; bundled: {', '.join(CORPORA)}")
        corpora = levels(spec, "corpus") or ["binding"]
        known = sorted({c.name for name in corpora for c in load_corpus(corpus_path(name))})
        check_levels(spec, "instance", lambda name: name == "all" or name in known,
                     lambda name: f"unknown corpus instance {name!r}; 'all' or one of "
                                  f"{', '.join(known)}")

    @classmethod
    def expander(cls, spec: Any) -> Expander:
        from armpa_opt.mission.corpus import corpus_path, load_corpus

        return expand_level("instance", "all", lambda factors: [
            c.name for c in load_corpus(corpus_path(factors.get("corpus", "binding")))])

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        from armpa_opt.mission.corpus import corpus_path, load_corpus

        corpus = load_corpus(corpus_path(cell.param("corpus") or "binding"))
        inst = {c.name: c for c in corpus}[cell.param("instance")]
        row = _solve_orienteering(cell, inst.network(), f"corpus:{inst.name}")
        weight = row["objective_value"] if row.get("route") else 0.0
        weight = weight if isinstance(weight, int | float) and math.isfinite(weight) else 0.0
        row.update(group=inst.group, n_nodes=inst.n_nodes, optimum=inst.optimum,
                   gap_to_optimum=(inst.optimum - weight) / inst.optimum)
        return metric_row(row)


@TASKS.register("oplib")
class OPLib(StudyTask):
    """A bundled OPLib instance (a depot tour, :mod:`armpa_opt.mission.tsplib`), one solver.

    ``instance = ["all"]`` expands to every bundled instance (Gen1-3, n <= 400),
    smallest first; the option ``max_nodes`` keeps those with at most that many
    nodes. ``ea4op`` is the score of EA4OP's published tour recomputed on the
    instance (OPLib corrected some Gen3 scores after the tours were written);
    ``ratio_to_ea4op`` is the solver's score over it.
    """

    factors = {
        "instance": "OPLib instance name (e.g. kroA150-gen3), or 'all'",
        **solver_factors("mission", variants=True),
        "max_nodes": "with instance 'all': only instances of at most this many nodes",
    }
    required = ("instance", "solver")
    metrics = {
        **SOLVE_METRICS,
        "score": "collected score (the depot's included)",
        "n_nodes": "nodes of the instance",
        "generation": "OPLib generation (gen1, gen2, gen3)",
        "ea4op": "score of EA4OP's published tour, recomputed",
        "ratio_to_ea4op": "score / EA4OP's score",
        "proven": "the solver proved its score optimal",
        "bound_gap": "(bound - score) / bound of an exact solver (0 when proven)",
    }

    @classmethod
    def check(cls, spec: Any) -> None:
        from armpa_opt.mission.tsplib import oplib_instances

        _check_common(spec, cls)
        known = set(oplib_instances())
        check_levels(spec, "instance", lambda name: name == "all" or name in known,
                     lambda name: f"unknown OPLib instance {name!r}; 'all' or a bundled name "
                                  f"such as kroA150-gen3")
        check_levels(spec, "max_nodes",
                     lambda n: isinstance(n, int) and not isinstance(n, bool) and n >= 3,
                     lambda n: f"must be an integer >= 3, got {n!r}")

    @classmethod
    def expander(cls, spec: Any) -> Expander:
        from armpa_opt.mission.tsplib import oplib_instances, oplib_size

        def names(factors: dict[str, Any]) -> list[str]:
            top = factors.get("max_nodes")
            return [n for n in oplib_instances() if top is None or oplib_size(n) <= top]

        return expand_level("instance", "all", names)

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        from armpa_opt.mission.tsplib import check_tour, load_oplib, oplib_path, oplib_reference

        name = cell.param("instance")
        network = load_oplib(oplib_path(name))
        row = _solve_orienteering(cell, network, f"oplib:{name}")
        ref = check_tour(network, oplib_reference(name).route).score
        score = row["objective_value"] if row["route"] is not None else 0.0
        bound = row.get("bound")
        finite = bound is not None and math.isfinite(bound) and bound > 0
        row.update(score=score, n_nodes=network.n_nodes, generation=name.rsplit("-", 1)[-1],
                   ea4op=ref, ratio_to_ea4op=score / ref,
                   proven=row["status"] == "optimal",
                   bound_gap=(bound - score) / bound if finite else math.nan)
        return metric_row(row)

