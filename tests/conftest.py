"""Test-wide isolation: the command line configures the toolkit's logger; each test starts
from the logger as it was (a CLI test run in process must not decide where the next test's
log records go)."""

from __future__ import annotations

import logging

import pytest


@pytest.fixture(autouse=True)
def _restore_toolkit_logger():
    log = logging.getLogger("armpa_opt")
    saved = (log.handlers[:], log.level, log.propagate)
    yield
    log.handlers[:], log.level, log.propagate = saved


@pytest.fixture(autouse=True)
def _restore_compute_threads():
    """A CLI command run in-process sets the helper-thread count; the next test starts at 1."""
    yield
    from armpa_opt.core.threads import set_compute_threads

    set_compute_threads(None)
