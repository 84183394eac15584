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


def test_set_before_numpy_loads_the_libraries_read_it_when_they_load():
    code = ("from armpa_opt.core.threads import single_threaded_blas as f; import sys, json; "
            "set_ = f(); loaded = 'numpy' in sys.modules; import numpy, scipy.linalg; "
            "from threadpoolctl import threadpool_info as i; print(json.dumps([set_, loaded, "
            "sorted({x['num_threads'] for x in i() if x['user_api'] == 'blas'})]))")
    full = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", code], env=full, capture_output=True,
                         text=True, check=True)
    assert json.loads(out.stdout) == [True, False, [1]]


def test_a_users_thread_count_is_left_alone():
    set_, _, threads = _probe({"OPENBLAS_NUM_THREADS": "2"})
    assert set_ is False
    assert threads == [2]


# ---------------------------------------------------------------- our own threads
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from armpa_opt.core.errors import ConfigError  # noqa: E402
from armpa_opt.core.solver import Timer  # noqa: E402
from armpa_opt.core.threads import (  # noqa: E402
    compute_threads,
    run_chunks,
    set_compute_threads,
)


@pytest.fixture
def threads():
    yield set_compute_threads
    set_compute_threads(None)


def test_a_library_call_runs_on_one_thread_unless_told(threads, monkeypatch):
    monkeypatch.delenv("ARMPA_THREADS", raising=False)
    assert compute_threads() == 1
    monkeypatch.setenv("ARMPA_THREADS", "3")
    assert compute_threads() == 3
    threads(2)
    assert compute_threads() == 2
    monkeypatch.setenv("ARMPA_THREADS", "many")
    threads(None)
    with pytest.raises(ConfigError, match="ARMPA_THREADS"):
        compute_threads()


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "x"])
def test_a_bad_thread_count_names_the_setting(threads, bad):
    with pytest.raises(ConfigError, match="threads"):
        threads(bad)


@pytest.mark.parametrize("n", [0, 1, 7, 16, 17, 100])
def test_chunks_cover_the_range_once_in_order(threads, n):
    threads(3)
    parts = run_chunks(lambda a, b: list(range(a, b)), n, min_chunk=4)
    assert [i for p in parts for i in p] == list(range(n))
    assert len(parts) == (min(3, n // 4) if n >= 8 else 1)


@pytest.mark.parametrize("scenario", ["ch6-s1", "ch6-s2"])
def test_path_costs_are_the_same_to_the_bit_on_any_number_of_threads(threads, scenario):
    from armpa_opt.motion.scenarios import build_scenario

    p = build_scenario(scenario, seed=3).problem()
    X = p.lower + np.random.default_rng(1).random((97, p.n_var)) * (p.upper - p.lower)
    from armpa_opt.motion.cost import evaluate

    threads(1)
    one = p.cost(X)
    # the independent oracle: the numpy reference cost of the same paths
    np.testing.assert_allclose(one, evaluate(p, X, reference=True).cost, rtol=1e-9)
    for k in (2, 3, 5):
        threads(k)
        assert np.array_equal(p.cost(X), one)


def test_helper_threads_cpu_is_charged_to_the_caller(threads):
    def burn(a, b):
        t = __import__("time").thread_time()
        while __import__("time").thread_time() - t < 0.02:
            pass
        return b - a

    threads(3)
    with Timer() as t:
        run_chunks(burn, 30, min_chunk=10)
    assert t.cpu >= 3 * 0.02 * 0.9  # three chunks' CPU, two of them on helper threads
