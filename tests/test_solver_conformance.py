"""The one solver contract, checked for every solver of both registries.

Each registered solver — mission or motion, metaheuristic, exact or local —
must: report a status consistent with its solution, give the same result for
the same seed, stop near its time limit, accept a warm start (and, if it uses
one, never end worse than it), reject bad settings when it is built, and turn
its backend's own failures — and only those — into an ERROR status. A new
solver joins this suite by being registered.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.result import Status
from armpa_opt.mission import MissionProblem, check_structure, generate_network
from armpa_opt.mission.solvers import REGISTRY as MISSION
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.solvers import REGISTRY as MOTION
from armpa_opt.world import GridMap, UniformCurrent, Vehicle, VortexCurrent

SOLVERS = [("mission", n) for n in MISSION] + [("motion", n) for n in MOTION]
IDS = [f"{layer}:{name}" for layer, name in SOLVERS]

# small runs: the first of these settings each solver has
FAST = {"pop_size": 12, "iterations": 8, "de_pop_size": 12, "de_iterations": 8,
        "n_starts": 2, "max_iter": 60, "heuristic_iterations": 8}
LONG = {"iterations": 10**6, "de_iterations": 10**6, "max_iter": 10**6, "n_starts": 10**4,
        "heuristic_iterations": 10**6}
BAD = {"pop_size": 0, "iterations": 0, "max_iter": 0, "n_starts": 0, "num_workers": 0,
       "threads": 0, "samples": -1, "max_nodes": 0, "de_pop_size": 0, "backend": "nope",
       "time_resolution": 0, "max_cuts": 0, "heuristic_freq": 0}
TIME_LIMIT, MARGIN = 0.5, 2.0  # seconds: a solver stops within MARGIN of its limit


def registry(layer):
    return MISSION if layer == "mission" else MOTION


def build(layer, name, settings):
    cls = registry(layer).get(name)
    return cls(**{k: v for k, v in settings.items() if k in cls.setting_names()})


def mission_network(k=10, seed=3):
    net = generate_network(GridMap.all_water(), n_nodes=k, seed=seed, n_tasks=k)
    return net.replace(budget=max(1.1 * net.shortest_time(), 0.3 * float(net.times.sum())))


def problem(layer, cls=None, *, hard=False):
    if layer == "mission":
        net = mission_network(40 if hard and cls is not None and cls.name != "brute-force"
                              else 10)
        return MissionProblem(net, objective=cls.objectives[0] if cls else "orienteering")
    if hard:
        field = VortexCurrent.random((0, 3000, 0, 3000), n_vortices=6, horizon=3000,
                                     update_period=300, seed=2)
        return make_leg_problem([200, 200, 30], [2800, 2600, 30], current=field, samples=60)
    return make_leg_problem([0, 0, 40], [800, 300, 40], current=UniformCurrent(0.4, -0.3),
                            vehicle=Vehicle(speed=2.0), samples=40)


def key(result):
    sol = result.solution
    sol = tuple(sol) if isinstance(sol, list | tuple) else (None if sol is None else
                                                             tuple(np.ravel(sol.x)))
    return (result.status, sol, result.objective, result.stats.history,
            result.stats.evaluations)


@pytest.mark.parametrize(("layer", "name"), SOLVERS, ids=IDS)
def test_status_matches_the_solution(layer, name):
    cls = registry(layer).get(name)
    p = problem(layer, cls)
    r = build(layer, name, FAST).solve(p, seed=0)
    assert r.solver == name and isinstance(r.status, Status)
    assert r.stats.wall_time > 0 and r.stats.cpu_time >= 0
    if r.status.has_solution:
        assert r.solution is not None and math.isfinite(r.objective)
        assert r.metrics["feasible"] or r.status is Status.TIME_LIMIT
        if layer == "mission":
            assert check_structure(p.network, r.solution) == []
    if r.status is Status.OPTIMAL:  # a proof: an exact solver, or a closed bound
        # (CP-SAT's scaled integer weights leave a relative gap of order 1e-5)
        assert cls.exact or (math.isfinite(r.bound) and r.gap <= 1e-4)
    if r.status is Status.ERROR:
        pytest.fail(f"{name} failed on a plain instance: {r.message}")


@pytest.mark.parametrize(("layer", "name"), SOLVERS, ids=IDS)
def test_same_seed_same_result(layer, name):
    cls = registry(layer).get(name)
    p = problem(layer, cls)
    s = build(layer, name, FAST)
    a, b = s.solve(p, seed=11), s.solve(p, seed=11)
    assert key(a)[:3] == key(b)[:3] and a.stats.history == b.stats.history
    if cls.stochastic and layer == "motion":
        # the seed reaches the search: in a vortex field (whose optimum is no
        # straight line) some other seed gives another run
        field = VortexCurrent.random((0, 3000, 0, 3000), n_vortices=5, horizon=0.0, seed=4)
        q = make_leg_problem([200, 200, 30], [2800, 2600, 30], current=field, samples=40)
        runs = [key(s.solve(q, seed=k)) for k in (12, 13, 14)]
        assert any(r != runs[0] for r in runs[1:])


@pytest.mark.parametrize(("layer", "name"), SOLVERS, ids=IDS)
def test_time_limit_is_honoured(layer, name):
    cls = registry(layer).get(name)
    if not cls.honours_time_limit:
        pytest.skip(f"{name} declares that it does not honour time limits")
    p = problem(layer, cls, hard=True)
    s = build(layer, name, {**FAST, **LONG})
    # warm: a process's first call also compiles the numba kernels, which no limit can
    # interrupt (docs/performance.md times that cold start); the limit is on the search
    s.solve(p, seed=0, time_limit=TIME_LIMIT)
    # a loaded machine (two test workers on two cores) can stall one run past the
    # margin; a solver that ignores its limit overruns every time, so it is measured
    # up to twice and fails only if both runs overrun
    runs = []
    for _ in range(2):
        t0 = time.perf_counter()
        r = s.solve(p, seed=0, time_limit=TIME_LIMIT)
        runs.append(time.perf_counter() - t0)
        assert r.status is not Status.ERROR, r.message
        if runs[-1] < TIME_LIMIT + MARGIN:
            break
    assert min(runs) < TIME_LIMIT + MARGIN, (
        f"{name} ran {', '.join(f'{t:.2f}' for t in runs)} s on a {TIME_LIMIT} s limit")


@pytest.mark.parametrize(("layer", "name"), SOLVERS, ids=IDS)
def test_warm_start_is_accepted_and_never_lost(layer, name):
    cls = registry(layer).get(name)
    p = problem(layer, cls)
    if layer == "mission":
        best = MISSION.get("brute-force")().solve(MissionProblem(p.network, p.objective))
        warm, value = best.solution, best.objective
        with pytest.raises(InputError, match="warm_start"):
            build(layer, name, FAST).solve(p, seed=0, warm_start=[p.network.end, 0])
    else:
        warm = p.straight()
        value = float(p.cost(warm[None])[0])
        with pytest.raises(InputError, match="warm_start"):
            build(layer, name, FAST).solve(p, seed=0, warm_start=warm[:-1])
    r = build(layer, name, FAST).solve(p, seed=0, warm_start=warm)
    assert r.status is not Status.ERROR, r.message
    if cls.supports_warm_start:
        better_or_equal = (r.objective >= value - 1e-9 if r.sense == "max"
                           else r.objective <= value + 1e-9)
        assert better_or_equal, f"{name} ended at {r.objective}, its warm start was {value}"


@pytest.mark.parametrize(("layer", "name"), SOLVERS, ids=IDS)
def test_bad_settings_are_refused_at_construction(layer, name):
    cls = registry(layer).get(name)
    with pytest.raises(ConfigError, match="no_such_setting"):
        cls(no_such_setting=1)
    bad = {k: v for k, v in BAD.items() if k in cls.setting_names()}
    assert bad, f"no bad value to try for {name}; settings: {sorted(cls.setting_names())}"
    for k, v in bad.items():
        with pytest.raises(ConfigError, match=k):
            cls(**{k: v})
    s = build(layer, name, FAST)
    p = problem(layer, cls)
    with pytest.raises(ConfigError, match="seed"):
        s.solve(p, seed=-1)
    with pytest.raises(ConfigError, match="time_limit"):
        s.solve(p, time_limit=0.0)


@pytest.mark.parametrize(("layer", "name"), SOLVERS, ids=IDS)
def test_only_backend_errors_become_an_error_status(layer, name, monkeypatch):
    cls = registry(layer).get(name)
    p = problem(layer, cls)

    def fail_with(exc):
        def boom(*args, **kwargs):
            raise exc

        monkeypatch.setattr(cls, "_solve", boom)

    for exc_type in cls.backend_errors:
        fail_with(exc_type("backend exploded"))
        r = build(layer, name, FAST).solve(p, seed=0)
        assert r.status is Status.ERROR and "backend exploded" in r.message
    # a programming error is never swallowed
    fail_with(ZeroDivisionError("a bug"))
    with pytest.raises(ZeroDivisionError):
        build(layer, name, FAST).solve(p, seed=0)


def test_cpu_time_is_the_solving_thread_s():
    """Two solves side by side in threads each report their own CPU, not the process's."""
    import time

    net = mission_network(30, seed=5)
    MISSION.get("de")(pop_size=10, iterations=2).solve(net, seed=0)  # imports, kernels
    out = {}

    def work(tag):
        out[tag] = MISSION.get("de")(pop_size=40, iterations=150).solve(net, seed=1)

    threads = [threading.Thread(target=work, args=(t,)) for t in "ab"]
    c0 = time.process_time()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    both = time.process_time() - c0
    for r in out.values():
        # each thread's CPU is its own share of what the process spent on both solves
        # (the process's CPU would be about all of it), and never above its wall time
        assert 0.0 < r.stats.cpu_time < 0.8 * both
        assert r.stats.cpu_time <= r.stats.wall_time + 0.05
    assert sum(r.stats.cpu_time for r in out.values()) <= both + 0.01


def test_registries_name_solvers_once():
    for reg in (MISSION, MOTION):
        for name in reg:
            cls = reg.get(name)
            assert cls.name == name and cls.layer in ("mission", "motion")
    with pytest.raises(ValueError, match="already registered"):
        MISSION.register("de")(type("Other", (), {}))
