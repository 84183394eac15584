"""The loader fuzz tests' example tally, reported at the end of the run."""

from __future__ import annotations

from collections import Counter

import pytest

EXAMPLES: Counter[str] = Counter()
"""Examples run per fuzz test (outcome ``loaded`` / ``rejected`` per loader)."""


@pytest.fixture(scope="session")
def tally() -> Counter[str]:
    """The session's example counter."""
    return EXAMPLES


def pytest_terminal_summary(terminalreporter) -> None:
    """Report how many fuzz examples ran, and how many inputs each loader accepted."""
    if not EXAMPLES:
        return
    total = sum(EXAMPLES.values())
    terminalreporter.write_sep("-", f"loader fuzzing: {total} examples")
    loaders = sorted({k.rsplit(":", 1)[0] for k in EXAMPLES})
    for name in loaders:
        ok, bad = EXAMPLES[f"{name}:loaded"], EXAMPLES[f"{name}:rejected"]
        terminalreporter.write_line(f"{name:40s} {ok + bad:6d} examples, {ok:5d} loaded")
