"""Threads: the numerical libraries' under the command line and the study workers, and ours.

The toolkit's numpy work is on small arrays (a population of 120 paths of 120
samples, 7 × 120 spline bases): a multi-threaded BLAS has little to share out
there, and a BLAS thread pool in each of several study workers would
oversubscribe the cores. The command line and every study worker therefore
run the BLAS single-threaded,
unless the user chose a thread count through the usual environment variables
(``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS``), which are
then left as they are. Solvers with their own threads (CP-SAT's
``num_workers``, HiGHS) are not affected.

Our own threads evaluate a population's paths side by side
(:func:`run_chunks`): the compiled cost kernels release the GIL, each path's
cost is computed alone, so the costs are the same, bit for bit, on any number
of threads. How many: :func:`set_compute_threads` (the command line's
``--threads``, default all cores), else the environment variable
``ARMPA_THREADS``, else 1 — a library call and a study worker (whose cells
already fill the cores) stay on one thread. The CPU time the helper threads
spend for a caller is charged to the caller's thread
(:func:`offloaded_cpu`), so a solver's reported CPU time is the same sum of
work with or without them.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections import defaultdict
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

from armpa_opt.core.errors import ConfigError

T = TypeVar("T")

_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")
_BLAS_ENV = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")
_done = False


def single_threaded_blas() -> bool:
    """Run the BLAS on one thread in this process (once); whether a limit was set.

    Nothing is changed if one of the thread-count environment variables is set.
    """
    global _done
    if _done:
        return False
    _done = True
    if any(os.environ.get(name) for name in _ENV):
        return False
    if "numpy" not in sys.modules:  # not loaded yet: the libraries read it when they load
        for name in _BLAS_ENV:
            os.environ[name] = "1"
        return True
    import numpy  # noqa: F401  (a limit applies to the libraries loaded when it is set)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
    return True


# ---------------------------------------------------------------- our own threads
_compute_threads: int | None = None
_pools: dict[int, ThreadPoolExecutor] = {}
_pool_lock = threading.Lock()
_offloaded: defaultdict[int, float] = defaultdict(float)


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _check_threads(value: object, field: str) -> int:
    if isinstance(value, str) and value.strip().isdigit():
        value = int(value)
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        raise ConfigError(field, f"must be an integer >= 1, got {value!r}")
    return value


def set_compute_threads(n: int | None) -> None:
    """Threads for a population's path costs in this process (``None``: back to the default).

    Raises:
        ConfigError: ``threads`` is not an integer >= 1.
    """
    global _compute_threads
    _compute_threads = None if n is None else _check_threads(n, "threads")


def compute_threads() -> int:
    """Threads a population's path costs may use now (see the module's text)."""
    if _compute_threads is not None:
        return _compute_threads
    env = os.environ.get("ARMPA_THREADS")
    return _check_threads(env, "ARMPA_THREADS") if env else 1


def offloaded_cpu() -> float:
    """CPU seconds helper threads have spent so far for the calling thread."""
    return _offloaded[threading.get_ident()]


def _executor(n: int) -> ThreadPoolExecutor:
    """The pool of ``n`` helper threads (made once per size, kept for the process)."""
    with _pool_lock:
        if n not in _pools:
            _pools[n] = ThreadPoolExecutor(max_workers=n, thread_name_prefix="armpa-cost")
        return _pools[n]


def run_chunks(fn: Callable[[int, int], T], n: int, *, min_chunk: int = 8) -> list[T]:
    """``fn(a, b)`` over contiguous chunks of ``range(n)``, in order, on :func:`compute_threads`.

    One chunk (a plain call) when one thread is set or ``n`` is small; else the
    calling thread computes the first chunk and pool threads the others, their
    CPU time charged to the caller (:func:`offloaded_cpu`). ``fn`` must release
    the GIL to gain anything and must not share output between chunks.
    """
    k = min(compute_threads(), n // max(min_chunk, 1))
    if k <= 1:
        return [fn(0, n)]
    bounds = [(i * n // k, (i + 1) * n // k) for i in range(k)]

    def timed(a: int, b: int) -> tuple[Any, float]:
        c0 = time.thread_time()
        out = fn(a, b)
        return out, time.thread_time() - c0

    pool = _executor(k - 1)
    futures = [pool.submit(timed, a, b) for a, b in bounds[1:]]
    first = fn(*bounds[0])
    rest = [f.result() for f in futures]
    _offloaded[threading.get_ident()] += sum(cpu for _, cpu in rest)
    return [first, *(out for out, _ in rest)]
