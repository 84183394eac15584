"""The command line and study workers run the BLAS on one thread unless the user chose."""

import json
import os
import subprocess
import sys

PROBE = (
    "import numpy, scipy.linalg, json; "
    "from armpa_opt.core.threads import single_threaded_blas as f; "
    "set_ = f(); again = f(); from threadpoolctl import threadpool_info as i; "
    "print(json.dumps([set_, again, sorted({x['num_threads'] for x in i() "
    "if x['user_api'] == 'blas'})]))"
)


def _probe(env):
    full = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    full.update(env)
    out = subprocess.run([sys.executable, "-c", PROBE], env=full, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout)


def test_one_blas_thread_by_default():
    set_, again, threads = _probe({})
    assert set_ is True and again is False
    assert threads == [1]


def test_a_users_thread_count_is_left_alone():
    set_, _, threads = _probe({"OPENBLAS_NUM_THREADS": "2"})
    assert set_ is False
    assert threads == [2]
