"""Motion-layer solvers, registered by name in :data:`REGISTRY`.

``de``, ``pso``, ``bbo`` (the book's planners), ``nlp-ipopt`` (CasADi/IPOPT
multistart) and ``hybrid`` (DE result polished by IPOPT), the peers
``scipy-de``, ``pymoo-de``, ``pymoo-pso``, and ``reachability`` (the global
reference: the time-optimal front on a grid, its route polished by IPOPT).
"""

# importing the solver modules registers their classes
from armpa_opt.motion.solvers import metaheuristics, nlp, peers, reference  # noqa: F401
from armpa_opt.motion.solvers.base import REGISTRY, MotionSolver, RunOutcome
from armpa_opt.motion.solvers.nlp import STATUS_MAP


def get_solver(name: str, **overrides) -> MotionSolver:
    """Instantiate the registered solver ``name`` with config overrides."""
    return REGISTRY.get(name)(**overrides)


__all__ = ["REGISTRY", "STATUS_MAP", "MotionSolver", "RunOutcome", "get_solver"]
