"""What a wheel ships: every package of the tree, the top-level folders by mapping, no links.

The wheel itself is built, installed into a fresh venv and run from an empty
folder by ``.ci/run`` (it needs the network for the dependencies).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from armpa_opt.core import resources

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
SETUPTOOLS = PYPROJECT["tool"]["setuptools"]


def _packages_on_disk() -> set[str]:
    return {".".join(p.parent.relative_to(ROOT).parts)
            for p in (ROOT / "armpa_opt").rglob("__init__.py")
            if "__pycache__" not in p.parts}


def test_the_package_list_names_every_package_of_the_tree():
    listed = set(SETUPTOOLS["packages"])
    mapped = set(SETUPTOOLS["package-dir"])
    assert listed - mapped == _packages_on_disk()
    assert mapped <= listed


@pytest.mark.parametrize(("package", "folder"), [("armpa_opt.formulations", "formulations"),
                                                   ("armpa_opt.study_specs", "studies")])
def test_top_level_folders_ship_by_mapping(package, folder):
    assert SETUPTOOLS["package-dir"][package] == folder
    assert SETUPTOOLS["package-data"][package] == ["*.toml"]
    assert any((ROOT / folder).glob("*.toml"))


def test_no_link_in_the_package_tree():
    links = [p for p in (ROOT / "armpa_opt").rglob("*") if p.is_symlink()]
    assert links == []


def test_a_checkout_finds_the_shipped_folders_at_the_top_level():
    assert resources.list_formulations() == sorted(
        p.stem for p in (ROOT / "formulations").glob("*.toml"))
    assert resources.list_study_specs() == sorted(
        p.stem for p in (ROOT / "studies").glob("*.toml"))
    assert resources.formulation_path("armpa_quick").resolve() == (
        ROOT / "formulations" / "armpa_quick.toml").resolve()
    assert resources.builtin_study_spec("oplib").resolve() == (
        ROOT / "studies" / "oplib.toml").resolve()
