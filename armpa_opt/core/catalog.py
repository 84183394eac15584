"""What the solver registries hold, known without importing one solver.

Listing the solvers, checking a solver's or a built-in scenario's name and
printing help need names and capabilities only, while the solver modules bring numpy, the compiled
kernels and their backends. ``catalog.json`` beside this module holds, per
layer, each registered solver's capabilities and module. It is generated
from the registries themselves::

    python -m armpa_opt.core.catalog          # rewrite catalog.json

and ``tests/test_registry.py`` fails when it no longer matches them, so a new
or changed solver cannot leave it behind.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

PACKAGES = {"mission": "armpa_opt.mission.solvers", "motion": "armpa_opt.motion.solvers"}
"""The package whose import registers each layer's solvers."""

_FILE = Path(__file__).with_name("catalog.json")


@cache
def catalog(layer: str) -> Any:
    """The layer's solvers by name: ``exact``, ``stochastic``, ``objectives``, ``requires``, ...

    ``catalog("scenarios")`` is the list of the built-in motion scenarios.

    Raises:
        KeyError: ``layer`` is not ``mission``, ``motion`` or ``scenarios``.
    """
    return json.loads(_FILE.read_text(encoding="utf-8"))[layer]


def describe(cls: type) -> dict[str, Any]:
    """One solver class's catalogue entry."""
    doc = (cls.__doc__ or "").strip()
    return {
        "module": cls.__module__,
        "layer": cls.layer,
        "exact": cls.exact,
        "stochastic": cls.stochastic,
        "supports_warm_start": cls.supports_warm_start,
        "objectives": list(cls.objectives),
        "requires": list(cls.requires),
        "doc": doc.splitlines()[0] if doc else "",
    }


def from_registries() -> dict[str, Any]:
    """The catalogue as the registries say it (imports every solver module)."""
    import importlib

    out = {}
    for layer, package in PACKAGES.items():
        registry = importlib.import_module(package).REGISTRY
        out[layer] = {name: describe(registry.get(name)) for name in registry}
    out["scenarios"] = list(importlib.import_module("armpa_opt.motion.scenarios").SCENARIOS)
    return out


def write() -> Path:
    """Rewrite ``catalog.json`` from the registries; its path."""
    _FILE.write_text(json.dumps(from_registries(), indent=1, sort_keys=True) + "\n",
                     encoding="utf-8")
    catalog.cache_clear()
    return _FILE


if __name__ == "__main__":  # pragma: no cover
    print(write())
