"""Abstractions shared by every layer: errors, results, solver registry, seeding.

The names load on first use (PEP 562), so importing the package root — which
reads the version from :mod:`armpa_opt.core.version` — stays free of numpy.
"""

from typing import Any

_WHERE = {
    "ArmpaError": "errors",
    "ConfigError": "errors",
    "InputError": "errors",
    "SolverUnavailableError": "errors",
    "Registry": "registry",
    "UnknownNameError": "registry",
    "SolveResult": "result",
    "SolverStats": "result",
    "Status": "result",
    "as_generator": "rng",
    "spawn_seeds": "rng",
    "Solver": "solver",
    "Timer": "solver",
}
__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        import importlib

        value = getattr(importlib.import_module(f"armpa_opt.core.{_WHERE[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'armpa_opt.core' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
