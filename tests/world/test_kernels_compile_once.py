"""Every compiled kernel is compiled (or loaded from its cache) once per process.

numba compiles a kernel again for each combination of argument types it meets, a
read-only array being a type of its own; a kernel called with its arrays sometimes
writable and sometimes read-only compiles again in the middle of a run (seconds of
CPU in a timed mission on a fresh install). The workload runs in a process of its own,
so that the calls of other tests do not count.
"""

import json
import subprocess
import sys

import pytest

from armpa_opt.world import _kernels

WORKLOAD = """
import json, numpy as np
from armpa_opt.synchron import ArmpaConfig, build_mission
from armpa_opt.motion.scenarios import build_scenario

from armpa_opt.world import _kernels as K
from armpa_opt.motion import _fastcost as F
from armpa_opt.motion import _marchkernel as M
from armpa_opt.mission import _decode_kernel as D
cfg = ArmpaConfig.model_validate({
    "network": {"nodes_min": 8, "nodes_max": 8, "n_tasks": 4, "budget": 9000},
    "solvers": {"mission_options": {"pop_size": 10, "iterations": 5},
                "motion_options": {"pop_size": 10, "iterations": 5}},
    "loop": {"replan_iterations": 3}})
world, net, harness = build_mission(cfg, seed=1)
harness.run(seed=1)  # forecast current, sensed and drifting obstacles, re-plans, decoding
for name in ("ch6-s1", "ch6-s2"):  # the vortex current in time, a map window, obstacles
    p = build_scenario(name, seed=1).problem()
    p.cost(np.random.default_rng(0).uniform(p.lower, p.upper, (5, p.lower.size)))
out = {}
for mod in (K, F, M, D):
    for name in dir(mod):
        fn = getattr(mod, name)
        if hasattr(fn, "signatures") and hasattr(fn, "py_func"):
            out[mod.__name__ + "." + name] = [str(s) for s in fn.signatures]
print(json.dumps(out))
"""


@pytest.mark.skipif(not _kernels.enabled(), reason="numba is not installed or switched off")
def test_each_kernel_has_one_specialisation_in_a_mission_and_the_scenarios():
    proc = subprocess.run([sys.executable, "-c", WORKLOAD], capture_output=True, text=True,
                          check=True)
    used = json.loads(proc.stdout.strip().splitlines()[-1])
    called = {name: sigs for name, sigs in used.items() if sigs}
    # the entry points the workload reaches from Python
    for name in ("armpa_opt.motion._fastcost._cost_kernel",
                 "armpa_opt.world._kernels.vortex_velocity",
                 "armpa_opt.world._kernels.vortex_drift",
                 "armpa_opt.world._kernels.obstacle_clearance",
                 "armpa_opt.mission._decode_kernel.decode_walks"):
        assert name in called
    assert {name: len(sigs) for name, sigs in called.items() if len(sigs) > 1} == {}


def test_frozen_is_a_read_only_contiguous_view_of_the_same_values():
    import numpy as np

    a = np.arange(12.0).reshape(3, 4)
    for src in (a, a.T, a[:, ::2], a.astype(np.float32)):
        v = _kernels.frozen(src)
        assert v.flags.c_contiguous and not v.flags.writeable
        assert v.dtype == np.float64 and np.array_equal(v, src)
    assert a.flags.writeable  # the caller's array is left writable
    assert _kernels.frozen([1, 0], np.bool_).dtype == np.bool_
