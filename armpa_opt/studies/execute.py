"""Running one cell in a worker: time it, catch its failure, return a plain record.

A cell that raises becomes an ``error`` record carrying the message (failures
are data); the runner stores it and the study goes on.
"""

from __future__ import annotations

import logging
import time
import traceback
from typing import Any

from armpa_opt.studies.tasks.base import CellInput

__all__ = ["execute_cell"]


def execute_cell(cell: CellInput) -> dict[str, Any]:
    """Run ``cell``; returns ``{key, status, row, message, cpu_time, wall_time, provenance}``.

    ``provenance`` is the worker's (:func:`armpa_opt.core.provenance.provenance`): the
    code, dependency versions and machine that computed the cell.

    ``status`` is ``"ok"`` or ``"error"`` (the exception's type and text in
    ``message``, its traceback's last lines in ``row["traceback"]``).
    """
    from armpa_opt.core.jsonio import to_jsonable
    from armpa_opt.core.provenance import provenance
    from armpa_opt.core.threads import set_compute_threads, single_threaded_blas
    from armpa_opt.studies.tasks import TASKS

    # backends' chatter stays in the worker
    logging.getLogger("armpa_opt").setLevel(logging.WARNING)
    single_threaded_blas()  # one BLAS thread per worker (armpa_opt.core.threads)
    set_compute_threads(1)  # the cells fill the cores: no helper threads inside one
    wall0, cpu0 = time.perf_counter(), time.process_time()
    try:
        row = TASKS.get(cell.task).run(cell)
        status, message = "ok", ""
    except Exception as exc:  # a failing cell is a result, not the end of the study
        interrupt = _interruption(exc)
        if interrupt is not None:  # the run was stopped: the cell is lost, not failed
            raise interrupt from exc
        status = "error"
        message = f"{type(exc).__name__}: {exc}"
        row = {"traceback": traceback.format_exc(limit=-4)}
    return {
        "key": cell.key,
        "status": status,
        "message": message,
        "row": to_jsonable(row),
        "cpu_time": time.process_time() - cpu0,
        "wall_time": time.perf_counter() - wall0,
        "provenance": provenance(),
    }


def _interruption(exc: BaseException) -> KeyboardInterrupt | None:
    """The interrupt hidden in ``exc``, if the cell failed only because the run was stopped.

    A stop (Ctrl-C, or SIGTERM turned into ``KeyboardInterrupt`` by the runner)
    that arrives while compiled code runs comes back from the call as a
    ``SystemError`` ("returned a result with an exception set") whose context is
    the ``KeyboardInterrupt``; storing it as the cell's error would record a
    stopped run as a failing cell.
    """
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return e
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return None
