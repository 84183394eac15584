"""Motion-leg cells store their profiles and path; the report draws Figs 6.8-6.9 and 6.12."""

from __future__ import annotations

import numpy as np
import pytest

from armpa_opt.studies import Store, load_spec, run_study
from armpa_opt.studies.report import write_report

SPEC = """
name = "legs_small"
title = "legs"
task = "motion_leg"
replicates = 2
metrics = ["path_time", "profiles", "path"]
[factors]
scenario = ["ch6-s2"]
solver = ["de", "pso"]
[settings]
de = {{ pop_size = 10, iterations = 4 }}
pso = {{ pop_size = 10, iterations = 4 }}
[[figures]]
kind = "profiles"
metric = "profiles"
file = "profiles.png"
[[figures]]
kind = "paths"
metric = "path"
file = "paths.png"
"""


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    folder = tmp_path_factory.mktemp("legs")
    spec_file = folder / "legs.toml"
    spec_file.write_text(SPEC.format(), encoding="utf-8")
    spec = load_spec(spec_file)
    run_study(spec, folder / "legs.sqlite")
    return spec, folder


def test_profiles_and_path_are_stored_with_the_vehicle_limits(store):
    spec, folder = store
    with Store.for_reading(folder / "legs.sqlite") as st:
        cells = st.cells()
    assert len(cells) == 4 and all(c.status == "ok" for c in cells)
    for c in cells:
        prof, path = c.metrics["profiles"], c.metrics["path"]
        assert len(prof["s"]) == len(prof["surge"]) == len(prof["sway"]) <= 60
        assert len(prof["s_yaw"]) == len(prof["yaw_rate"])
        assert prof["s"][0] >= 0 and prof["s"][-1] == pytest.approx(1.0, abs=0.02)
        assert np.all(np.diff(prof["s"]) > 0)
        # the REMUS-100 limits of the chapter-6 vehicle travel with the profile
        assert prof["u_max"] > 0 and prof["sway_max"] > 0 and prof["yaw_rate_max"] > 0
        # the path runs from the leg's start to its goal; the window's land is kept
        assert [path["x"][0], path["y"][0]] == pytest.approx(path["start"], abs=1e-3)
        assert [path["x"][-1], path["y"][-1]] == pytest.approx(path["goal"], abs=1e-3)
        land = path["land"]
        assert land is not None and len({len(r) for r in land["rows"]}) == 1
        assert "1" in "".join(land["rows"])  # the Whitsunday window has land in it
        assert all(r > 0 for *_, r in path["obstacles"])


def test_report_draws_the_profile_and_path_figures(store):
    spec, folder = store
    text = write_report(spec, folder / "legs.sqlite", folder / "page.md").read_text()
    for name in ("profiles.png", "paths.png"):
        png = next(folder.rglob(name))
        assert png.stat().st_size > 5_000
        assert name in text
