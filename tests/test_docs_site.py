"""The documentation site's configuration matches the pages on disk.

``mkdocs build --strict`` (run by CI with the ``docs`` extra) renders the site;
these checks need no mkdocs: every page in the nav exists, every page under
``docs/`` is in the nav (a new page is not silently left out of the site),
local links and images of the pages point at files, and every ``::: target``
of the API reference imports.
"""

import importlib
import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).parents[1]
CONFIG = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
DOCS = ROOT / CONFIG.get("docs_dir", "docs")


def _excluded(rel: str) -> bool:
    """Whether a docs-relative path falls under one of ``exclude_docs``'s folder patterns."""
    patterns = [p.strip() for p in CONFIG.get("exclude_docs", "").splitlines() if p.strip()]
    for pattern in patterns:
        assert pattern.endswith("/") and "*" not in pattern, f"unsupported pattern {pattern!r}"
        if rel.startswith(pattern.lstrip("/")):
            return True
    return False


def _nav_pages(node) -> list[str]:
    if isinstance(node, str):
        return [] if node.startswith(("http://", "https://")) else [node]
    if isinstance(node, list):
        return [p for item in node for p in _nav_pages(item)]
    if isinstance(node, dict):
        return [p for value in node.values() for p in _nav_pages(value)]
    raise AssertionError(f"unexpected nav entry {node!r}")


NAV = _nav_pages(CONFIG["nav"])
PAGES = sorted(
    p.relative_to(DOCS).as_posix()
    for p in DOCS.rglob("*.md")
    if not _excluded(p.relative_to(DOCS).as_posix())
)
API_TARGETS = sorted(
    {
        m
        for page in (DOCS / "api").glob("*.md")
        for m in re.findall(r"^::: *([\w.]+)", page.read_text(encoding="utf-8"), re.M)
    }
)


def test_config_is_the_expected_site():
    assert CONFIG["site_name"] == "armpa_opt"
    assert CONFIG["theme"]["name"] == "material"
    assert CONFIG.get("site_dir", "site") == "site"
    assert "site/" in (ROOT / ".gitignore").read_text(encoding="utf-8").splitlines()
    handlers = next(
        p["mkdocstrings"] for p in CONFIG["plugins"] if isinstance(p, dict) and "mkdocstrings" in p
    )["handlers"]
    assert handlers["python"]["options"]["docstring_style"] == "google"


def test_study_stores_are_not_pages():
    assert _excluded("results/zermelo.sqlite")
    assert not _excluded("studies/zermelo.md")


def test_nav_has_no_duplicates():
    assert len(NAV) == len(set(NAV)), sorted(p for p in NAV if NAV.count(p) > 1)


@pytest.mark.parametrize("page", NAV)
def test_nav_page_exists(page):
    assert (DOCS / page).is_file(), f"mkdocs.yml lists {page}, which is not under docs/"


def test_every_page_is_in_the_nav():
    assert "index.md" in PAGES and "studies/index.md" in PAGES
    missing = [p for p in PAGES if p not in NAV]
    assert not missing, f"pages not in the nav of mkdocs.yml: {missing}"


def test_every_study_is_in_the_nav():
    """The generated index links each study page; each of those is a nav entry."""
    index = (DOCS / "studies" / "index.md").read_text(encoding="utf-8")
    linked = re.findall(r"\]\(([\w-]+\.md)\)", index)
    assert linked
    assert all(f"studies/{name}" in NAV for name in linked), linked


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)[^)]*\)")


@pytest.mark.parametrize("page", PAGES)
def test_local_links_point_at_files(page):
    text = (DOCS / page).read_text(encoding="utf-8")
    text = re.sub(r"```.*?```", "", text, flags=re.S)  # code blocks hold no links
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        path = target.split("#", 1)[0]
        assert not path.startswith("/"), f"{page}: absolute link {target}"
        resolved = (DOCS / page).parent / path
        assert resolved.exists(), f"{page}: link {target} points at no file"
        assert not _excluded(resolved.resolve().relative_to(DOCS.resolve()).as_posix()), (
            f"{page}: link {target} points into an excluded folder"
        )


def test_api_reference_covers_the_layers():
    for module in (
        "armpa_opt",
        "armpa_opt.core.solver",
        "armpa_opt.mission.solvers",
        "armpa_opt.motion.solvers",
        "armpa_opt.synchron.harness",
        "armpa_opt.world.current",
        "armpa_opt.studies.spec",
        "armpa_opt.optim",
    ):
        assert module in API_TARGETS, module
    assert all(f"api/{p.name}" in NAV for p in (DOCS / "api").glob("*.md"))


@pytest.mark.parametrize("target", API_TARGETS)
def test_api_target_imports(target):
    try:
        importlib.import_module(target)
    except ModuleNotFoundError as exc:
        if exc.name != target:
            raise  # a module the target needs is missing
        # an object inside a module: the module imports and has it
        module, _, name = target.rpartition(".")
        assert hasattr(importlib.import_module(module), name), target


def test_ci_builds_the_site_strictly():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert re.search(r'pip install .*"\.\[docs\]"', ci)
    assert re.search(r"mkdocs build --strict", ci)
