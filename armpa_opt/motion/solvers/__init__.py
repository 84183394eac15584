"""Motion-layer solvers, registered by name in :data:`REGISTRY`.

``de``, ``pso``, ``bbo`` (the book's planners), ``nlp-ipopt`` (CasADi/IPOPT
multistart) and ``hybrid`` (DE result polished by IPOPT), and the peers
``scipy-de``, ``pymoo-de``, ``pymoo-pso``.
"""

from armpa_opt.core.registry import Registry
from armpa_opt.motion.solvers.base import MotionSolver, RunOutcome
from armpa_opt.motion.solvers.metaheuristics import BBOMotion, DEMotion, PSOMotion
from armpa_opt.motion.solvers.nlp import STATUS_MAP, HybridNLP, NLPIpopt
from armpa_opt.motion.solvers.peers import PymooDE, PymooPSO, ScipyDE

REGISTRY: Registry[type[MotionSolver]] = Registry("motion solver")
"""Motion solvers by name."""

for _cls in (DEMotion, PSOMotion, BBOMotion, NLPIpopt, HybridNLP, ScipyDE, PymooDE, PymooPSO):
    REGISTRY.register(_cls.name)(_cls)


def get_solver(name: str, **overrides) -> MotionSolver:
    """Instantiate the registered solver ``name`` with config overrides."""
    return REGISTRY.get(name)(**overrides)


__all__ = ["REGISTRY", "STATUS_MAP", "MotionSolver", "RunOutcome", "get_solver"]
