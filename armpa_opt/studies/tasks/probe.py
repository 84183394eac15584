"""A synthetic cell for testing the runner: numbers from the seed, on-demand failures.

``value`` and ``noise`` depend only on the seed and the factors. ``fail = true``
raises; ``kill_marker = PATH`` SIGKILLs the worker process once (when PATH does
not exist yet it is created first, so the re-run succeeds); ``sleep`` waits.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np

from armpa_opt.studies.tasks.base import TASKS, CellInput, StudyTask, check_options


@TASKS.register("probe")
class Probe(StudyTask):
    """Runner test cell: deterministic numbers from the seed; raise, sleep or die on demand."""

    factors = {
        "solver": "any label",
        "x": "a number added to the value",
        "fail": "raise ValueError",
        "kill_marker": "SIGKILL the worker once, creating this file first",
        "kill_key": "only kill in the cell whose x equals this",
        "sleep": "seconds to wait",
    }
    metrics = {"value": "seed-derived number", "noise": "seed-derived number",
               "history": "list", "cpu_time": "s", "pid": "worker process id"}

    @classmethod
    def check(cls, spec: Any) -> None:
        check_options(spec, cls)

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        if cell.param("sleep"):
            time.sleep(float(cell.param("sleep")))
        marker = cell.param("kill_marker")
        if marker and cell.param("kill_key", cell.param("x")) == cell.param("x"):
            path = Path(marker)
            if not path.exists():
                path.write_text(str(os.getpid()))
                os.kill(os.getpid(), signal.SIGKILL)
        if cell.param("fail"):
            raise ValueError(f"probe failure requested (x={cell.param('x')})")
        label = str(cell.param("solver", ""))
        rng = np.random.default_rng([cell.seed, sum(map(ord, label))])
        value = float(rng.normal()) + float(cell.param("x", 0.0))
        return {"solver": label, "value": value, "noise": float(rng.uniform()),
                "history": np.cumsum(rng.uniform(size=5)).tolist(),
                "cpu_time": 0.0, "pid": os.getpid()}
