"""Numbers in prose come from the stores: the expression language and the page markers."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from armpa_opt.core.errors import InputError
from armpa_opt.studies import Store, load_spec, run_study
from armpa_opt.studies.frames import frame
from armpa_opt.studies.values import evaluate, fill, render, splice_values


@pytest.fixture
def probe(write_spec, tmp_path):
    spec_file = write_spec()
    spec = load_spec(spec_file)
    run_study(spec, tmp_path / "s.sqlite")
    with Store.for_reading(tmp_path / "s.sqlite") as s:
        df = frame(s, spec, scalars=True)
    return spec_file, tmp_path / "s.sqlite", df


def test_statistics_filters_and_arithmetic(probe):
    _, _, df = probe
    a = df[df["solver"] == "a"]
    assert evaluate(df, "mean value solver=a") == pytest.approx(a["value"].mean())
    assert evaluate(df, "median value solver=a x=1") == pytest.approx(
        a[a["x"] == 1.0]["value"].median())
    assert evaluate(df, "count value x=0,2") == 12
    assert evaluate(df, "max value-x solver=b") == pytest.approx(
        (df[df.solver == "b"]["value"] - df[df.solver == "b"]["x"]).max())
    assert evaluate(df, "mean value*100/x x=2") == pytest.approx(
        (df[df.x == 2.0]["value"] * 100 / 2).mean())
    assert evaluate(df, "nunique seed") == 3
    assert evaluate(df, "q1 noise") == pytest.approx(np.percentile(df["noise"], 25))
    assert evaluate(df, "mean value x=1") == evaluate(df, "mean value x=1.0")  # numbers as numbers
    # comparisons: 1 where they hold, over the arithmetic of both sides
    assert evaluate(df, "share value<0.3") == pytest.approx((df["value"] < 0.3).mean())
    assert evaluate(df, "sum value-x>noise solver=b") == (
        (a := df[df.solver == "b"])["value"] - a["x"] > a["noise"]).sum()


def test_formats_and_inline_fill(probe):
    _, _, df = probe
    assert render(14070.0, "x|,.0f") == "14\u2009070"
    assert render(0.5234, "x|.1%") == "52.3%"
    assert render(0.123456, "x") == "0.1235"
    # a float residue below the printed digits has no sign; a real negative keeps it
    assert render(-5e-18, "x|.2f") == "0.00"
    assert render(-2e-4, "x|.1%") == "0.0%"
    assert render(-0.004, "x|.2f") == "0.00"
    assert render(-0.006, "x|.2f") == "-0.01"
    assert render(-1e-20, "x|.2e") == "-1.00e-20"
    text = fill("n = {{count value|.0f}} cells, {{count value solver=a|.0f}} of a", df, "t")
    assert text == "n = 18 cells, 9 of a"


@pytest.mark.parametrize("expr, match", [
    ("average value", "STAT COLUMN"),
    ("mean", "STAT COLUMN"),
    ("mean nope", "no column 'nope'"),
    ("mean value nofactor=1", "no factor 'nofactor'"),
    ("mean value solver", "FACTOR=LEVEL"),
    ("mean value solver=zzz", "no completed cell"),
    ("mean value|q", "bad format"),
    ("share value<1>0", "one comparison"),
])
def test_bad_expressions_name_the_problem(probe, expr, match):
    _, _, df = probe
    with pytest.raises(InputError, match=match):
        render(evaluate(df, expr, "page.md"), expr)


def test_page_markers_are_rewritten_from_the_store(probe, tmp_path):
    spec_file, store, df = probe
    root = tmp_path / "root"
    (root / "studies").mkdir(parents=True)
    (root / "docs" / "results").mkdir(parents=True)
    shutil.copy(spec_file, root / "studies" / "probe_small.toml")
    shutil.copy(store, root / "docs" / "results" / "probe_small.sqlite")
    page = root / "docs" / "topic.md"
    page.write_text("We ran <!--v probe_small: count value|.0f -->999<!--/v--> cells; the "
                    "mean of a is <!--v probe_small: mean value solver=a|.3f -->x<!--/v-->.\n")
    assert splice_values(page, root)
    want = f"{df[df.solver == 'a']['value'].mean():.3f}"
    assert page.read_text() == (
        "We ran <!--v probe_small: count value|.0f -->18<!--/v--> cells; the mean of a is "
        f"<!--v probe_small: mean value solver=a|.3f -->{want}<!--/v-->.\n")
    assert not splice_values(page, root)  # again: nothing changes
    page.write_text("<!--v nostudy: count value -->1<!--/v-->")
    with pytest.raises(InputError, match="nostudy"):
        splice_values(page, root)
