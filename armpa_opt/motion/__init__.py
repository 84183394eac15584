"""Motion layer: leg problems, B-spline paths, kinematics, cost (6-14), solvers, re-planning."""

from armpa_opt.motion.cost import Evaluation, evaluate, reference_cost
from armpa_opt.motion.metrics import PlannedPath, make_path, path_metrics, profiles
from armpa_opt.motion.penalty import VIOLATION_KINDS, PenaltyWeights
from armpa_opt.motion.problem import LegProblem, make_leg_problem
from armpa_opt.motion.spline import SplineBasis

__all__ = [
    "VIOLATION_KINDS",
    "Evaluation",
    "LegProblem",
    "PlannedPath",
    "PenaltyWeights",
    "SplineBasis",
    "evaluate",
    "make_leg_problem",
    "make_path",
    "path_metrics",
    "profiles",
    "reference_cost",
]
