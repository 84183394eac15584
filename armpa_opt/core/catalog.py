"""What the solver registries hold, known without importing one solver.

Listing the solvers, checking a solver's or a built-in scenario's name and
printing help need names and capabilities only, while the solver modules bring numpy, the compiled
kernels and their backends. ``catalog.json`` beside this module holds, per
layer, each registered solver's capabilities and module. It is generated
from the registries themselves (by :mod:`armpa_opt._catalog`, above both
layers)::

    python -m armpa_opt._catalog          # rewrite catalog.json

and ``tests/test_registry.py`` fails when it no longer matches them, so a new
or changed solver cannot leave it behind.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

CATALOG_FILE = Path(__file__).with_name("catalog.json")
"""Where the catalogue is stored (package data)."""


@cache
def catalog(layer: str) -> Any:
    """The layer's solvers by name: ``exact``, ``stochastic``, ``objectives``, ``requires``, ...

    ``catalog("scenarios")`` is the list of the built-in motion scenarios.

    Raises:
        KeyError: ``layer`` is not ``mission``, ``motion`` or ``scenarios``.
    """
    return json.loads(CATALOG_FILE.read_text(encoding="utf-8"))[layer]
