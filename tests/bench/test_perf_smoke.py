"""Smoke test of the benchmark command: the quick mode writes every row (no timings)."""

import pytest

from armpa_opt.bench import perf


@pytest.mark.slow
def test_quick_mode_writes_every_row(tmp_path):
    out = tmp_path / "performance.md"
    assert perf.main(["perf", "--quick", "--out", str(out), "--json",
                      str(tmp_path / "rows.json")]) == 0
    text = out.read_text(encoding="utf-8")
    assert "## Machine" in text and "python -m armpa_opt.bench perf" in text
    rows = [line.split("|")[1].strip() for line in text.splitlines()
            if line.startswith("| ") and not line.startswith("| row")]
    assert set(perf.ROWS) <= set(rows)


def test_render_is_separate_from_measuring():
    rows = [perf._row("path cost", "compiled", "µs/path", [1.0, 2.0, 3.0], "≤ 20")]
    page = perf.render(rows, {"cores": "2"})
    assert "| path cost | compiled | 2 | 1.5–2.5 | µs/path | 3 | ≤ 20 |" in page
