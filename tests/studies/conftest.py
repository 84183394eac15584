"""Small study specs written into a test's folder."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

PROBE = """
name = "probe_small"
title = "probe"
task = "probe"
replicates = {replicates}
metrics = ["value", "noise", "history"]
[factors]
solver = ["a", "b"]
x = [0.0, 1.0, 2.0]
{extra}
[[tables]]
kind = "summary"
metrics = ["value", "noise"]
[[tables]]
kind = "ranking"
metrics = ["value"]
book = {{ value = "a > b" }}
[[figures]]
kind = "boxplot"
metric = "value"
file = "value.png"
[[figures]]
kind = "convergence"
metric = "history"
file = "history.png"
"""


@pytest.fixture
def write_spec(tmp_path: Path):
    def write(text: str = PROBE, name: str = "probe.toml", **fmt) -> Path:
        fmt.setdefault("replicates", 3)
        fmt.setdefault("extra", "")
        path = tmp_path / name
        path.write_text(textwrap.dedent(text.format(**fmt)), encoding="utf-8")
        return path

    return write


VOLATILE = {"cpu_time", "wall_time", "pid", "run_id", "finished", "host", "cell_cpu_time",
            "cell_wall_time"}


def stable_rows(store_path: Path) -> dict[str, tuple]:
    """Cell key -> everything but timing, host and pid."""
    from armpa_opt.studies import Store

    with Store.for_reading(store_path) as store:
        out = {}
        for c in store.cells():
            row = {k: v for k, v in c.row.items() if k not in VOLATILE}
            metrics = {k: v for k, v in c.metrics.items() if k not in VOLATILE}
            out[c.key] = (c.index, c.replicate, c.seed, repr(sorted(c.factors.items())),
                          c.status, c.message, repr(sorted(metrics.items())),
                          repr(sorted(row.items())))
        return out
