"""Run the installed ``armpa`` command as a user does: one subprocess per call.

Tests (and scripts) that check the command line go through the console
script that ``pip install`` wrote, so a missing runtime dependency or a broken
entry point fails them as it would fail a user.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

from armpa_opt.core.resources import installed_script


def run_installed(
    *args: str, cwd: str | Path | None = None, timeout: float = 600
) -> subprocess.CompletedProcess:
    """Run ``armpa ARGS...``; returns the completed process (text stdout/stderr)."""
    env = {**os.environ, "COLUMNS": "200"}
    return subprocess.run(
        [str(installed_script()), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        env=env,
    )
