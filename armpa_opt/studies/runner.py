"""Running a study: the cells an executor runs, the store the runner alone writes.

Executors yield finished cell records as they come; ``local`` is a process
pool (spawn context; ``workers=1`` runs in this process), ``dask`` runs on
``dask.distributed`` (a ``LocalCluster`` of single-threaded worker processes, or
an existing scheduler). A worker that dies takes its cells with it: the pool
is restarted and those cells re-run (at most ``MAX_RESTARTS`` times); cells
still lost after that stay missing and ``--resume`` runs them.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.studies.execute import execute_cell
from armpa_opt.studies.spec import Cell, StudySpec, expand_cells
from armpa_opt.studies.store import Store
from armpa_opt.studies.tasks import TASKS, CellInput

__all__ = ["EXECUTORS", "RunSummary", "plan_cells", "run_study"]

EXECUTORS = ("local", "dask")
MAX_RESTARTS = 3
HEARTBEAT = 5.0


@dataclass
class RunSummary:
    """What one ``run_study`` call did."""

    total: int
    skipped: int
    run: int = 0
    failed: int = 0
    lost: int = 0
    wall_time: float = 0.0
    message: str = ""
    lost_keys: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        """Whether every cell of the study now has a row."""
        return self.lost == 0


class Progress(Protocol):
    """What the runner tells a progress display."""

    def start(self, total: int, todo: int) -> None: ...  # noqa: D102

    def update(self, *, done: int, failed: int, running: int) -> None: ...  # noqa: D102

    def stop(self) -> None: ...  # noqa: D102


class _Silent:
    def start(self, total: int, todo: int) -> None:
        pass

    def update(self, *, done: int, failed: int, running: int) -> None:
        pass

    def stop(self) -> None:
        pass


def plan_cells(
    spec: StudySpec,
    limit: int | None = None,
    only: Mapping[str, Sequence[Any]] | None = None,
) -> list[Cell]:
    """The study's cells in order: those whose factors match ``only``, the first ``limit``.

    Args:
        spec: The study.
        limit: Keep only the first ``limit`` cells (after ``only``).
        only: Factor name -> the levels to keep (a cell matches when each named factor
            is at one of its listed levels); a cell's seed and key do not depend on it,
            so a filtered run stores exactly the rows a full run would.

    Raises:
        ConfigError: For a factor the spec does not have or a level it does not list.
    """
    cells = expand_cells(spec, TASKS.get(spec.task).expander(spec))
    if only:
        keep = _check_only(spec, only, cells)
        cells = [c for c in cells
                 if all(str(c.factors[name]) in levels for name, levels in keep.items())]
    return cells[:limit] if limit is not None else cells


def _check_only(spec: StudySpec, only: Mapping[str, Sequence[Any]], cells: Sequence[Cell]
                ) -> dict[str, set[str]]:
    """The levels to keep per factor.

    A level is known when the spec lists it or an expansion made it
    (``instance = ["all"]`` stands for every instance).
    """
    keep: dict[str, set[str]] = {}
    for name, levels in only.items():
        if name not in spec.factors:
            raise ConfigError("--only", f"study {spec.name} has no factor {name!r}; its "
                              f"factors: {', '.join(spec.factors)}")
        known = list(dict.fromkeys([str(v) for v in spec.factors[name]]
                                   + [str(c.factors[name]) for c in cells]))
        wanted = {str(v) for v in levels}
        unknown = sorted(wanted - set(known))
        if unknown:
            raise ConfigError("--only", f"factor {name} has no level {', '.join(unknown)}; "
                              f"its levels: {', '.join(known)}")
        keep[name] = wanted
    return keep


def _inputs(spec: StudySpec, cells: list[Cell]) -> dict[str, CellInput]:
    return {c.key: CellInput(task=spec.task, key=c.key, seed=c.seed, factors=c.factors,
                             formulation=spec.formulation, settings=spec.settings,
                             options=spec.options) for c in cells}


# ---------------------------------------------------------------- executors

Tick = Callable[[int], None]
"""Called every few seconds and after each cell with the number of cells running."""


def _run_inline(inputs: list[CellInput], tick: Tick) -> Iterator[dict[str, Any]]:
    for cell in inputs:
        tick(1)
        yield execute_cell(cell)
    tick(0)


def _exit_with_parent(parent: int) -> None:
    """Pool-worker initializer: end the worker once the runner that started it is gone.

    A SIGKILLed runner would otherwise leave its workers computing cells nobody stores.
    """
    import threading

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(2.0)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _run_pool(inputs: list[CellInput], workers: int, tick: Tick,
              lost: list[CellInput]) -> Iterator[dict[str, Any]]:
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    todo = list(inputs)
    for _attempt in range(MAX_RESTARTS + 1):
        if not todo:
            return
        broken: list[CellInput] = []
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                   initializer=_exit_with_parent, initargs=(os.getpid(),))
        try:
            pending = {pool.submit(execute_cell, c): c for c in todo}
            while pending:
                tick(min(workers, len(pending)))
                finished, _ = wait(pending, timeout=HEARTBEAT, return_when=FIRST_COMPLETED)
                for fut in finished:
                    cell = pending.pop(fut)
                    try:
                        outcome = fut.result()
                    except BrokenProcessPool:
                        broken.append(cell)
                        continue
                    yield outcome
        except BaseException:  # a stop: the cells in flight and queued are not waited for
            _terminate_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        todo = broken
    lost.extend(todo)


def _terminate_workers(pool) -> None:
    """End a process pool's workers at once (SIGTERM), whatever they are running.

    ``shutdown(cancel_futures=True)`` cancels only the cells not yet handed to a
    worker; those running and those already in the pool's call queue would run to
    the end (minutes of CPU for large cells) with nobody to store them. The
    workers do not get the runner's SIGTERM themselves.
    """
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        if proc.is_alive():
            proc.terminate()


def _run_dask(inputs: list[CellInput], workers: int, scheduler: str | None, tick: Tick,
              lost: list[CellInput]) -> Iterator[dict[str, Any]]:
    try:
        from distributed import Client, LocalCluster, wait
    except ImportError:
        raise ConfigError("--executor", "dask needs dask.distributed: pip install "
                          "'armpa_opt[dask]'") from None
    import logging

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=30)
        except OSError as exc:
            raise InputError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    try:
        pending = {client.submit(execute_cell, c, key=f"armpa-cell-{c.key}-{time.time_ns()}",
                                 pure=False): c for c in inputs}
        n_workers = max(len(client.scheduler_info().get("workers", {})), 1)
        while pending:
            tick(min(n_workers, len(pending)))
            try:
                done, _ = wait(list(pending), timeout=HEARTBEAT, return_when="FIRST_COMPLETED")
            except TimeoutError:
                continue
            for fut in done:
                cell = pending.pop(fut)
                if fut.status == "finished":
                    yield fut.result()
                else:  # the cell's worker died repeatedly (KilledWorker) or it was cancelled
                    lost.append(cell)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------- the run


def run_study(
    spec: StudySpec,
    store_path: str | Path,
    *,
    workers: int = 1,
    executor: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    force: bool = False,
    retry_errors: bool = False,
    limit: int | None = None,
    only: Mapping[str, Sequence[Any]] | None = None,
    quick: bool = False,
    progress: Progress | None = None,
) -> RunSummary:
    """Run the missing cells of ``spec`` into the store at ``store_path``.

    Args:
        spec: The validated study (its quick version for a quick run).
        store_path: The SQLite store (its folder must exist).
        workers: Worker processes.
        executor: ``local`` (process pool) or ``dask``.
        scheduler: Address of a running dask scheduler (``dask`` only).
        resume: Run the cells missing from a partly filled store.
        force: Re-run every cell; also replaces a store of another spec version.
        retry_errors: With ``resume``, also re-run the cells stored as errors.
        limit: Only the first ``limit`` cells.
        only: Only the cells at these factor levels (see :func:`plan_cells`).
        quick: Recorded in the store (the spec is already the quick version).
        progress: Display to update.

    Raises:
        ConfigError: For a bad option, or a task whose backend is missing.
        InputError: For a bad store location, a store of another spec, a store
            already being written, or a partly filled store without ``resume``.
    """
    _check_options(executor, workers, scheduler, limit)
    task = TASKS.get(spec.task)
    task.preflight()
    cells = plan_cells(spec, limit, only)
    progress = progress or _Silent()
    store = Store.for_writing(store_path)
    t0 = time.perf_counter()
    summary = RunSummary(total=len(cells), skipped=0)
    status = "refused"
    previous = _terminate_as_interrupt()
    try:
        store.acquire(executor=executor, workers=workers)
        store.bind_spec(spec, quick=quick, force=force)
        todo, nothing = _cells_to_run(spec, store, cells, resume=resume, force=force,
                                      retry_errors=retry_errors)
        if nothing:
            summary.skipped = len(cells)
            summary.message = nothing
            status = "nothing"
            return summary
        summary.skipped = len(cells) - len(todo)
        status = "interrupted"
        summary = _execute(spec, store, todo, summary, workers, executor, scheduler, progress)
        status = "complete" if summary.complete else "incomplete"
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        progress.stop()
        summary.wall_time = time.perf_counter() - t0
        if store.token is not None:
            store.release(status=status, run=summary.run, failed=summary.failed,
                          lost=summary.lost, wall=summary.wall_time)
        store.close()
    return summary


def _terminate_as_interrupt() -> Any:
    """Let SIGTERM end a run like Ctrl-C, so its lease and run record are closed.

    Returns the previous handler, or ``None`` off the main thread (no handlers there).
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    return signal.signal(signal.SIGTERM, interrupt)


def _check_options(executor: str, workers: int, scheduler: str | None,
                   limit: int | None) -> None:
    """Refuse an unknown executor, a bad worker count or limit, a stray scheduler."""
    if executor not in EXECUTORS:
        raise ConfigError("--executor", f"must be one of {', '.join(EXECUTORS)}, got "
                          f"{executor!r}")
    if not isinstance(workers, int) or workers < 1:
        raise ConfigError("--workers", f"must be an integer >= 1, got {workers!r}")
    if scheduler is not None and executor != "dask":
        raise ConfigError("--scheduler", "only with --executor dask")
    if limit is not None and limit < 1:
        raise ConfigError("--limit", f"must be >= 1, got {limit}")


def _cells_to_run(spec: StudySpec, store: Store, cells: list[Cell], *, resume: bool,
                  force: bool, retry_errors: bool) -> tuple[list[Cell], str]:
    """The cells to run, or none and the message saying why nothing runs.

    Raises:
        InputError: For a partly filled store without ``resume`` (and without ``force``).
    """
    stored = store.statuses()
    if force:
        return cells, ""
    todo = [c for c in cells if c.key not in stored
            or (retry_errors and stored[c.key] == "error")]
    have = len(cells) - len(todo)
    if not todo:
        errors = sum(stored.get(c.key) == "error" for c in cells)
        return [], (f"study {spec.name} is complete: {len(cells)} cells in "
                    f"{store.path} ({errors} errors); nothing to run "
                    "(--force re-runs every cell"
                    + (", --resume --retry-errors the failed ones)" if errors else ")"))
    if have and not resume:
        raise InputError(
            f"store {store.path} already has {have} of {len(cells)} cells of study "
            f"{spec.name}; pass --resume to run the {len(todo)} missing, or --force to "
            "re-run every cell")
    return todo, ""


@dataclass
class _Ticker:
    """Refreshes the progress display, and the store's lease every ``HEARTBEAT`` s."""

    store: Store
    summary: RunSummary
    progress: Progress
    last_beat: float = field(default_factory=time.monotonic)

    def __call__(self, running: int) -> None:
        self.progress.update(done=self.summary.run, failed=self.summary.failed,
                             running=running)
        if time.monotonic() - self.last_beat > HEARTBEAT:
            self.store.heartbeat()
            self.last_beat = time.monotonic()


def _execute(spec: StudySpec, store: Store, todo: list[Cell], summary: RunSummary,
             workers: int, executor: str, scheduler: str | None,
             progress: Progress) -> RunSummary:
    by_key = {c.key: c for c in todo}
    inputs = list(_inputs(spec, todo).values())
    digest = spec.spec_hash()
    lost: list[CellInput] = []
    tick = _Ticker(store, summary, progress)
    progress.start(summary.total, len(todo))

    if executor == "dask":
        outcomes = _run_dask(inputs, workers, scheduler, tick, lost)
    elif workers == 1:
        outcomes = _run_inline(inputs, tick)
    else:
        outcomes = _run_pool(inputs, workers, tick, lost)
    for outcome in outcomes:
        store.write(by_key[outcome["key"]], outcome, spec.metrics, digest)
        summary.run += 1
        summary.failed += outcome["status"] == "error"
    summary.lost = len(lost)
    summary.lost_keys = [c.key for c in lost]
    progress.update(done=summary.run, failed=summary.failed, running=0)
    return summary
