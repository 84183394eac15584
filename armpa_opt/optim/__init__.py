"""The book's population-based optimisers, shared by the mission and motion layers."""

from armpa_opt.optim.base import Engine, EngineConfig, OptimResult, minimize
from armpa_opt.optim.bbo import BBO, BBOConfig
from armpa_opt.optim.de import DE, DEConfig
from armpa_opt.optim.pso import PSO, PSOConfig

ENGINES: dict[str, type[EngineConfig]] = {"de": DEConfig, "pso": PSOConfig, "bbo": BBOConfig}
"""Engine configuration classes by the short names the layers register them under."""

__all__ = [
    "BBO",
    "BBOConfig",
    "DE",
    "DEConfig",
    "ENGINES",
    "Engine",
    "EngineConfig",
    "OptimResult",
    "PSO",
    "PSOConfig",
    "minimize",
]
