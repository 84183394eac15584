"""armpa_opt: mission-motion planning of autonomous underwater vehicles.

Implements the Augmented Reactive Mission-Motion Planning Architecture (ARMPA):
a mission layer (task routing on an operation network), a motion layer
(B-spline paths through currents, coastline and obstacles), the Synchron
closed loop that runs both, and exact-solver baselines for each layer.

The top-level functions are the quickest way in::

    from armpa_opt import generate_network, solve_mission, solve_leg, run_mission, load_world

    net = generate_network(30, seed=1)
    result = solve_mission(net, "milp-cpsat")

They are imported on first use, so ``import armpa_opt`` stays light.
"""

from typing import Any

from armpa_opt.core.version import __version__

__all__ = [
    "CurrentExport",
    "PreparedLeg",
    "PreparedMission",
    "__version__",
    "cluster_map_image",
    "export_current",
    "extract_map",
    "generate_network",
    "load_config",
    "load_network",
    "load_world",
    "prepare_leg",
    "prepare_mission",
    "run_mission",
    "solve_leg",
    "solve_mission",
]

_API = frozenset(__all__) - {"__version__"}


def __getattr__(name: str) -> Any:
    # PEP 562: the API module (and numpy, the solvers, ...) load on first access
    if name in _API:
        from armpa_opt import _api

        value = getattr(_api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'armpa_opt' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | _API)
