"""Registries build their entries from settings tables, naming the field of any refusal."""

import pytest

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.solvers import REGISTRY as MISSION
from armpa_opt.motion.solvers import REGISTRY as MOTION


def test_build_returns_the_configured_solver():
    de = MISSION.build("de", {"pop_size": 12}, where="solvers.de")
    assert de.name == "de" and de.config.engine.pop_size == 12
    assert MOTION.build("pso", None, where="x").name == "pso"


@pytest.mark.parametrize(("name", "settings", "field", "text"), [
    ("nope", {}, "solvers.mission", "unknown mission solver 'nope'; registered: "),
    ("de", {"pop_siz": 3}, "solvers.de.pop_siz", "not a setting"),
    ("de", {"pop_size": -3}, "solvers.de.pop_size", ""),
    ("de", {"pop_size": {"a": 1}}, "solvers.de.pop_size", ""),
])
def test_a_refusal_names_its_field(name, settings, field, text):
    with pytest.raises(ConfigError) as info:
        MISSION.build(name, settings, where="solvers.de", name_field="solvers.mission")
    assert info.value.field == field
    assert text in str(info.value)


def test_the_solver_catalogue_matches_the_registries():
    """catalog.json (read by listings and help without importing solvers) is not stale.

    After adding or changing a solver, regenerate it: ``python -m armpa_opt._catalog``.
    """
    from armpa_opt._catalog import from_registries
    from armpa_opt.core.catalog import catalog

    catalog.cache_clear()
    live = from_registries()
    assert {layer: catalog(layer) for layer in live} == live


def test_the_catalogue_is_read_without_importing_a_solver():
    import subprocess
    import sys

    code = ("import sys; from armpa_opt.core.catalog import catalog; "
            "names = sorted(catalog('mission')) + sorted(catalog('motion')); "
            "heavy = [m for m in ('numpy', 'numba', 'armpa_opt.mission.solvers', "
            "'armpa_opt.motion.solvers') if m in sys.modules]; print(len(names), heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split(maxsplit=1)
    assert int(out[0]) >= 20 and out[1].strip() == "[]"
