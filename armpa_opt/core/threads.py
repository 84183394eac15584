"""Threads of the numerical libraries under the command line and the study workers.

The toolkit's numpy work is on small arrays (a population of 120 paths of 120
samples, 7 × 120 spline bases): a multi-threaded BLAS has little to share out
there, and a BLAS thread pool in each of several study workers would
oversubscribe the cores. The command line and every study worker therefore
run the BLAS single-threaded,
unless the user chose a thread count through the usual environment variables
(``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS``), which are
then left as they are. Solvers with their own threads (CP-SAT's
``num_workers``, HiGHS) are not affected.
"""

from __future__ import annotations

import os

_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")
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
    import numpy  # noqa: F401  (a limit applies to the libraries loaded when it is set)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
    return True
