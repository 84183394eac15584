"""Abstractions shared by every layer: errors, results, solver registry, seeding."""

from armpa_opt.core.errors import ArmpaError, ConfigError, InputError, SolverUnavailableError
from armpa_opt.core.registry import Registry, UnknownNameError
from armpa_opt.core.result import SolveResult, SolverStats, Status
from armpa_opt.core.rng import as_generator, spawn_seeds
from armpa_opt.core.solver import Solver, Timer

__all__ = [
    "ArmpaError",
    "ConfigError",
    "InputError",
    "Registry",
    "SolveResult",
    "Solver",
    "SolverStats",
    "SolverUnavailableError",
    "Status",
    "Timer",
    "UnknownNameError",
    "as_generator",
    "spawn_seeds",
]
