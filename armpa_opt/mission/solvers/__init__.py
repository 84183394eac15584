"""Mission solvers, registered by name in :data:`REGISTRY`.

Importing this package registers every solver: the book's metaheuristics
(``de``, ``pso``, ``bbo``), their memetic variants with a route local search
(``de-ls``, ``pso-ls``, ``bbo-ls``), pymoo's multi-objective ``nsga2`` / ``nsga3``, the
exact ``milp-cpsat``, ``milp-mip`` and ``milp-cvxpy`` models, the ``milp-bc``
branch-and-cut on SCIP, the
``knapsack-bound`` relaxation, ``brute-force`` enumeration, and
``cpsat-anytime`` (a heuristic route hinting a time-limited CP-SAT run).
"""

from armpa_opt.mission.solvers import (  # noqa: F401  (importing registers the solvers)
    anytime,
    bounds,
    branchcut,
    brute,
    cpsat,
    cvxpy_model,
    memetic,
    metaheuristics,
    mip,
    moo,
)
from armpa_opt.mission.solvers.base import REGISTRY, MissionSolver, as_problem, route_result

__all__ = ["REGISTRY", "MissionSolver", "as_problem", "get_solver", "route_result"]


def get_solver(name: str, **config: object) -> MissionSolver:
    """Instantiate the solver registered as ``name`` with configuration overrides.

    Raises:
        UnknownNameError: If no solver has that name (the message lists the known ones).
    """
    return REGISTRY.get(name)(**config)
