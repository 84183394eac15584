"""Writes :mod:`armpa_opt.core.catalog`'s ``catalog.json`` from the solver registries.

It sits above both layers (it imports their registries); the catalogue itself
is read from ``core`` without importing either. Run ``python -m
armpa_opt._catalog`` after adding or changing a solver.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from armpa_opt.core.catalog import CATALOG_FILE, catalog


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
    from armpa_opt.mission.solvers import REGISTRY as MISSION
    from armpa_opt.motion.scenarios import SCENARIOS
    from armpa_opt.motion.solvers import REGISTRY as MOTION

    out: dict[str, Any] = {layer: {name: describe(registry.get(name)) for name in registry}
                           for layer, registry in (("mission", MISSION), ("motion", MOTION))}
    out["scenarios"] = list(SCENARIOS)
    return out


def write() -> Path:
    """Rewrite ``catalog.json`` from the registries; its path."""
    CATALOG_FILE.write_text(json.dumps(from_registries(), indent=1, sort_keys=True) + "\n",
                     encoding="utf-8")
    catalog.cache_clear()
    return CATALOG_FILE


if __name__ == "__main__":  # pragma: no cover
    print(write())
