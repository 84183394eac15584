"""The cases of the ``perf`` study and its page: every row as median and IQR over seeds.

Comparisons are measured side by side in one process (A and B alternating),
and reported as ratios. CPU times are process times (``time.process_time``);
whole missions run as child processes whose CPU time and peak memory come
from the operating system's accounting of the finished child.

Functions ``bench_*`` return rows (dicts); the ``perf`` study task runs one case
per cell (:func:`run_case`), :func:`rows_from_store` merges a store's cells into
rows and :func:`render` writes them as ``docs/performance.md`` (``armpa docs
build``, through the task's ``docs_page``).
"""

from __future__ import annotations

import contextlib
import functools
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

COMMAND = ("armpa study run perf --workers 1 --store docs/results/perf.sqlite` and "
           "`armpa docs build")
ROWS = (
    "path cost",
    "motion de",
    "motion peers",
    "nlp-ipopt",
    "reachability",
    "mission solvers",
    "priority decoding",
    "cp-sat 50 nodes",
    "whole mission",
    "parallel throughput",
    "numba cold/warm",
    "cold one-shot",
    "threads",
)


# ---------------------------------------------------------------- helpers
def _stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    if a.size == 0:
        return {"median": float("nan"), "q1": float("nan"), "q3": float("nan"), "n": 0}
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "n": int(a.size)}


def _row(row: str, variant: str, unit: str, values: list[float], target: str = "",
         **extra: object) -> dict:
    return {"row": row, "variant": variant, "unit": unit, **_stats(values), "target": target,
            "values": [float(v) for v in values], **extra}


@contextlib.contextmanager
def _numba(enabled: bool) -> Iterator[None]:
    from armpa_opt.world import _kernels

    old = _kernels.ENABLED
    _kernels.ENABLED = enabled and _kernels.AVAILABLE
    try:
        yield
    finally:
        _kernels.ENABLED = old


def _cpu(fn: Callable[[], object], reps: int = 1) -> float:
    t = time.process_time()
    for _ in range(reps):
        fn()
    return (time.process_time() - t) / reps


def _side_by_side(fa: Callable[[], object], reps_a: int, fb: Callable[[], object], reps_b: int,
                  pop: int) -> tuple[float, float]:
    """µs per path of two evaluations of ``pop`` paths timed A B A B A B (best of three each)."""
    a, b = [], []
    for _ in range(3):
        a.append(_cpu(fa, reps_a))
        b.append(_cpu(fb, reps_b))
    return min(a) / pop * 1e6, min(b) / pop * 1e6


def _leg(seed: int):
    from armpa_opt.motion.scenarios import build_scenario

    return build_scenario("ch6-s2", seed=seed).problem()


def _random_paths(p, seed: int, pop: int) -> np.ndarray:
    """``pop`` decision vectors of leg ``p`` drawn uniformly within its bounds.

    Args:
        p: The motion problem (its ``lower``, ``upper`` and ``n_var``).
        seed: Seed of the draw.
        pop: How many vectors.

    Returns:
        A ``(pop, p.n_var)`` array.
    """
    rng = np.random.default_rng(seed)
    return p.lower + rng.random((pop, p.n_var)) * (p.upper - p.lower)


def _max_rel_diff(ca: np.ndarray, cb: np.ndarray) -> float:
    """The largest ``|ca - cb| / |cb|`` over the entries where the reference ``cb`` is finite."""
    fin = np.isfinite(cb)
    return float(np.max(np.abs(ca[fin] - cb[fin]) / np.abs(cb[fin])))


# ---------------------------------------------------------------- motion layer
def bench_path_cost(seeds: list[int], reps: int = 20, pop: int = 120) -> list[dict]:
    """µs per path evaluation on ch6-s2 legs: compiled kernel vs the numpy reference.

    The reference runs with every compiled kernel off (the whole-array numpy code,
    what ``ARMPA_OPT_NO_NUMBA=1`` gives), i.e. the cost as it was before compilation.
    """
    from armpa_opt.motion.cost import reference_cost

    def numpy_cost(p, X):
        with _numba(False):
            return reference_cost(p, X)

    from armpa_opt.motion import _fastcost
    from armpa_opt.world import _kernels as K
    from armpa_opt.world import _vortextable as VT

    fast, ref, ratio, err = [], [], [], []
    table, table_ratio, table_err, build_ms, spacing = [], [], [], [], []
    for seed in seeds:
        p = _leg(seed)
        X = _random_paths(p, seed, pop)
        p.cost(X)  # compile / load
        fa, fb = _side_by_side(lambda p=p, X=X: p.cost(X), reps,
                               lambda p=p, X=X: numpy_cost(p, X), max(reps // 10, 1), pop)
        fast.append(fa)
        ref.append(fb)
        ratio.append(fb / fa)
        exact = numpy_cost(p, X)
        err.append(_max_rel_diff(p.cost(X), exact))
        # the same leg with the field read from its bicubic table
        vt = K.cached_vortex_tables(p.current)
        first = K.frozen(np.arange(vt[1].shape[0]), dtype=np.int64)
        t0 = time.process_time()
        built = VT.build(vt, first, p.bounds, VT.TOLERANCE * p.speed)
        build_ms.append((time.process_time() - t0) * 1e3)
        spacing.append(built[6] if built is not None else math.nan)
        q = p.replace(current_sampling="table")
        q.cost(X)
        ft, fe = _side_by_side(lambda q=q, X=X: q.cost(X), reps,
                               lambda p=p, X=X: p.cost(X), reps, pop)
        table.append(ft)
        table_ratio.append(fe / ft)
        table_err.append(_max_rel_diff(q.cost(X), exact))
        _fastcost._BAKED.pop(p.current, None)
    return [
        _row("path cost", "compiled", "µs/path", fast, "≤ 20 µs/path, ≥ 10× today"),
        _row("path cost", "numpy reference", "µs/path", ref),
        _row("path cost", "speed-up (numpy/compiled)", "×", ratio, "≥ 10×"),
        _row("path cost", "max relative difference", "", err, "≤ 1e-9"),
        _row("path cost, vortex table", "compiled, current read from its table", "µs/path",
             table, "≤ 6 µs/path"),
        _row("path cost, vortex table", "speed-up (analytic field / table)", "×", table_ratio),
        _row("path cost, vortex table", "max relative difference to the numpy reference", "",
             table_err, "≤ 1e-4"),
        _row("path cost, vortex table", "table build (every snapshot, checked)", "ms CPU",
             build_ms),
        _row("path cost, vortex table", "table spacing", "m", spacing),
    ]


GRID_SPACING = 100.0
"""Node spacing (m) of the gridded copy of a leg's vortex field in the gridded-cost case."""


def gridded_leg(seed: int):
    """A ch6-s2 leg and the same leg in a gridded copy of its vortex field.

    The field is sampled every :data:`GRID_SPACING` metres over the leg's window, at
    its layers' depths and every 300 s over the leg's first hour and a half (a
    NetCDF-like field of 36 × 36 × 3 × 19 nodes for a 3.5 km window), and read back
    as a :class:`~armpa_opt.world.gridded.GriddedCurrent`.
    """
    from armpa_opt.world.gridded import open_current, to_dataset

    p = _leg(seed)
    field = p.current
    times = p.t0 + np.arange(0.0, 5401.0, 300.0)
    ds = to_dataset(field, bounds=p.bounds, spacing=GRID_SPACING, depths=field.depths,
                    times=times)
    return p, p.replace(current=open_current(ds))


def bench_gridded_cost(seeds: list[int], reps: int = 20, pop: int = 120) -> list[dict]:
    """µs per path in a gridded current vs the analytic vortex field it was sampled from.

    The same decision vectors on the same ch6-s2 leg, both with the compiled kernel
    (A B A B …); the gridded field is read at each segment's mid-time (a fixed point
    per segment), the vortex field once per segment in its snapshot.
    """
    from armpa_opt.motion.cost import reference_cost

    grid_us, vortex_us, ratio, err = [], [], [], []
    for seed in seeds:
        p, pg = gridded_leg(seed)
        X = _random_paths(p, seed, pop)
        p.cost(X), pg.cost(X)  # compile / load
        fa, fb = _side_by_side(lambda X=X, pg=pg: pg.cost(X), reps,
                               lambda X=X, p=p: p.cost(X), reps, pop)
        grid_us.append(fa)
        vortex_us.append(fb)
        ratio.append(fa / fb)
        err.append(_max_rel_diff(pg.cost(X), reference_cost(pg, X)))
    return [
        _row("path cost, gridded current", "compiled", "µs/path", grid_us),
        _row("path cost, gridded current", "analytic vortex field (same leg)", "µs/path",
             vortex_us),
        _row("path cost, gridded current", "ratio gridded / analytic", "×", ratio, "≤ 2×"),
        _row("path cost, gridded current", "max relative difference (compiled vs numpy)", "",
             err, "≤ 1e-9"),
    ]


def _motion(name: str, problem, seed: int, **settings):
    from armpa_opt.motion.solvers import get_solver

    solver = get_solver(name, **settings)
    t = time.process_time()
    res = solver.solve(problem, seed=seed)
    return time.process_time() - t, res


def _evals_to_reach(res, target: float, pop: int) -> float:
    hist = list(res.stats.history)
    for i, h in enumerate(hist):
        if h <= target:
            return float((i + 1) * pop)
    return float("nan")


def bench_motion(seeds: list[int], peers: tuple[str, ...] = ("scipy-de", "pymoo-de", "pso"),
                 pop: int = 120, iterations: int = 100, numpy_seeds: int = 1) -> list[dict]:
    """Motion DE at book settings per ch6-s2 leg, and its peers on the same fast cost."""
    rows: list[dict] = []
    de_cpu, de_np, de_ratio = [], [], []
    per: dict[str, dict[str, list[float]]] = {
        n: {"cpu": [], "ratio": [], "evals": [], "evals_ratio": []} for n in peers}
    for i, seed in enumerate(seeds):
        p = _leg(seed)
        p.cost(p.straight()[None])
        for name in ("de", *peers) if i == 0 else ():  # untimed: each solver's first call
            _motion(name, p, seed, pop_size=10, iterations=2)
        t_de, r_de = _motion("de", p, seed, pop_size=pop, iterations=iterations)
        de_cpu.append(t_de)
        if i < numpy_seeds:
            with _numba(False):
                t_np, r_np = _motion("de", _leg(seed), seed, pop_size=pop,
                                     iterations=iterations)
            de_np.append(t_np)
            de_ratio.append(t_np / t_de)
            if abs(r_np.objective - r_de.objective) > 1e-9 * abs(r_de.objective):
                rows.append({"row": "motion de", "variant": "numpy and compiled outcomes differ",
                             "unit": "", **_stats([r_np.objective - r_de.objective])})
        results = {"de": r_de}
        for name in peers:
            t, r = _motion(name, p, seed, pop_size=pop, iterations=iterations)
            per[name]["cpu"].append(t)
            per[name]["ratio"].append(t / t_de)
            results[name] = r
        target = max(r.objective for r in results.values())  # all reach the worst final
        e_de = _evals_to_reach(r_de, target, pop)
        for name in peers:
            e = _evals_to_reach(results[name], target, pop)
            per[name]["evals"].append(e)
            per[name]["evals_ratio"].append(e / e_de if e_de else float("nan"))
    rows.append(_row("motion de", "compiled cost", "s CPU/leg", de_cpu, "≤ 0.3 s"))
    if de_np:
        rows.append(_row("motion de", "numpy reference cost", "s CPU/leg", de_np))
        rows.append(_row("motion de", "speed-up (numpy/compiled)", "×", de_ratio))
    for name in peers:
        d = per[name]
        rows.append(_row("motion peers", f"{name}", "s CPU/leg", d["cpu"],
                         note=f"equal budget {pop}×{iterations}"))
        rows.append(_row("motion peers", f"{name} / de CPU time", "×", d["ratio"]))
        rows.append(_row("motion peers", f"{name} evaluations to reach the worst final cost",
                         "evals", d["evals"]))
        rows.append(_row("motion peers", f"{name} / de evaluations to that cost", "×",
                         d["evals_ratio"]))
    return rows


def bench_nlp(seeds: list[int]) -> list[dict]:
    """``nlp-ipopt`` with its default starts per ch6-s2 leg (CPU seconds)."""
    cpu = []
    for seed in seeds:
        t, _ = _motion("nlp-ipopt", _leg(seed), seed)
        cpu.append(t)
    return [_row("nlp-ipopt", "default starts", "s CPU/leg", cpu, "≤ 2 s")]


def bench_reference(seeds: list[int]) -> list[dict]:
    """The ``reachability`` reference per ch6-s2 leg (CPU seconds, one-shot).

    The front alone, the whole solve, and the whole solve against ``nlp-ipopt`` on
    the same leg; each solve builds its own leg window, currents and NLP.
    """
    from armpa_opt.motion.reachability import arrival_front

    front, whole, ratio = [], [], []
    for seed in seeds:
        leg = _leg(seed)
        front.append(_cpu(lambda leg=leg: arrival_front(leg, 20.0)))
        t_ref, _ = _motion("reachability", leg, seed)
        t_nlp, _ = _motion("nlp-ipopt", leg, seed)
        whole.append(t_ref)
        ratio.append(t_ref / t_nlp)
    return [_row("reachability", "front at 20 m", "s CPU/leg", front, "≤ 30 s"),
            _row("reachability", "front + fit + polish", "s CPU/leg", whole),
            _row("reachability", "whole solve / nlp-ipopt", "×", ratio)]


# ---------------------------------------------------------------- mission layer
def _network(seed: int, n_nodes: int = 50):
    from armpa_opt._api import generate_network

    return generate_network(n_nodes, seed=seed)


def bench_mission(seeds: list[int], pop: int = 70, iterations: int = 100) -> list[dict]:
    """Mission DE/PSO/BBO at book settings on 50-node networks (CPU s per solve)."""
    from armpa_opt._api import solve_mission

    rows = []
    nets = {seed: _network(seed) for seed in seeds}
    for name in ("de", "pso", "bbo"):  # untimed: each solver's first call in the process
        solve_mission(nets[seeds[0]], name, seed=0, pop_size=10, iterations=2)
    for name in ("de", "pso", "bbo"):
        cpu = []
        for seed in seeds:
            net = nets[seed]
            t = time.process_time()
            solve_mission(net, name, seed=seed, pop_size=pop, iterations=iterations)
            cpu.append(time.process_time() - t)
        rows.append(_row("mission solvers", name, "s CPU/solve", cpu, "≤ 0.1 s"))
    return rows


def bench_decode(seeds: list[int], n: int = 2000) -> list[dict]:
    """Priority decoding throughput at 50 nodes: compiled vs numpy walk."""
    from armpa_opt.mission.decode import _decode_batch_numpy, decode_batch

    fast, ref, ratio = [], [], []
    for seed in seeds:
        net = _network(seed)
        keys = np.random.default_rng(seed).uniform(-100, 100, (n, net.n_nodes))
        decode_batch(net, keys[:2])
        a = min(_cpu(lambda n=net, k=keys: decode_batch(n, k)) for _ in range(3))
        b = min(_cpu(lambda n=net, k=keys: _decode_batch_numpy(n, k)) for _ in range(3))
        fast.append(n / a)
        ref.append(n / b)
        ratio.append(b / a)
    return [
        _row("priority decoding", "compiled", "routes/s", fast, "≥ 1e5 routes/s"),
        _row("priority decoding", "numpy walk", "routes/s", ref),
        _row("priority decoding", "speed-up", "×", ratio),
    ]


def bench_cpsat(seeds: list[int], time_limit: float = 30.0) -> list[dict]:
    """CP-SAT on 50-node networks (wall seconds to a proven optimum)."""
    from armpa_opt._api import solve_mission

    wall, proven = [], []
    for seed in seeds:
        net = _network(seed)
        t = time.perf_counter()
        res = solve_mission(net, "milp-cpsat", seed=seed, time_limit=time_limit)
        wall.append(time.perf_counter() - t)
        proven.append(float(res.status.value == "optimal"))
    return [_row("cp-sat 50 nodes", "milp-cpsat", "s wall", wall, "≤ 2 s",
                 note=f"proven optimal in {int(sum(proven))}/{len(proven)}")]


# ---------------------------------------------------------------- whole missions
_LAUNCH = (
    "import json, os, sys, time\n"
    "t = time.perf_counter()\n"
    "pid = os.fork()\n"
    "if pid == 0:\n"
    "    fd = os.open(os.devnull, os.O_RDWR)\n"
    "    out = os.environ.pop('ARMPA_LAUNCH_STDOUT', None)\n"
    "    os.dup2(os.open(out, os.O_WRONLY | os.O_CREAT | os.O_TRUNC) if out else fd, 1)\n"
    "    os.dup2(fd, 2)\n"
    "    os.execv(sys.argv[1], sys.argv[1:])\n"
    "_, status, u = os.wait4(pid, 0)\n"
    "print(json.dumps([os.waitstatus_to_exitcode(status), u.ru_utime + u.ru_stime,\n"
    "                  time.perf_counter() - t, u.ru_maxrss]))\n"
)
"""Runs a command as its own child and prints its exit code, CPU, wall and peak RSS (KB).

The child's output is discarded, or written to the file ``ARMPA_LAUNCH_STDOUT`` names.

The command is forked from this small launcher rather than from the benchmark: a child
started by a large process inherits that process's resident-set high-water mark in its
``ru_maxrss`` (Linux records the old address space's peak at ``exec``), so a mission
launched straight from a study worker would report the worker's peak, not its own."""


@functools.cache
def _bytecode_compiled() -> None:
    """Compile the package's modules to bytecode, as any install does.

    A child process then reads the compiled modules instead of compiling its imports
    again, which it would do on every start where writing bytecode is switched off
    (``PYTHONDONTWRITEBYTECODE``). Nothing happens where the files exist or cannot be
    written.
    """
    import compileall

    import armpa_opt

    compileall.compile_dir(str(Path(armpa_opt.__file__).parent), quiet=2)


@functools.cache
def _warm_kernels() -> None:
    """Fly two untimed missions, once per process, before any timed one.

    A small one (``armpa_quick``) and one of the timed configuration (``armpa_ch7``,
    seed 0, not a timed seed): its mission objective and leg sizes compile kernels
    of their own. A timed mission then finds every compiled kernel in numba's disk
    cache (the first run after an install compiles them, in the timed process's own
    CPU time and peak RSS: the ``numba`` case measures that cold start).
    """
    with tempfile.TemporaryDirectory() as tmp:
        for config in ("armpa_quick", "armpa_ch7"):
            _child(_run_args(0, config, tmp))


def _child(args: list[str], env: dict | None = None) -> tuple[float, float, float]:
    """Run a child; return (CPU s, wall s, peak RSS MB) from its own accounting.

    A mission that ran but failed (exit 1) counts like any other; an error (exit 2 or a
    crash) raises.
    """
    out = subprocess.run([sys.executable, "-c", _LAUNCH, *args], env=env,
                         capture_output=True, text=True, check=True)
    code, cpu, wall, rss_kb = json.loads(out.stdout.strip().splitlines()[-1])
    if code not in (0, 1):  # `armpa run` exits 1 for a mission that failed
        raise RuntimeError(f"{' '.join(args)} exited with {code}")
    return float(cpu), float(wall), float(rss_kb) / 1024.0


def _child_output(args: list[str]) -> tuple[float, float, float, str]:
    """:func:`_child` of a command whose standard output is kept: (CPU, wall, RSS, stdout)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "stdout"
        cpu, wall, rss = _child(args, env={**os.environ, "ARMPA_LAUNCH_STDOUT": str(out)})
        return cpu, wall, rss, out.read_text()


def _run_command(seed: int, config: str, out: str) -> list[str]:
    """``armpa run``'s arguments for one mission (after any root option)."""
    return ["run", "--config", config, "--seed", str(seed), "--json", "-o", out]


def _run_args(seed: int, config: str, out: str) -> list[str]:
    return [sys.executable, "-m", "armpa_opt.cli.main", *_run_command(seed, config, out)]


YARDSTICK = (
    "import numpy as np\n"
    "x = np.random.default_rng(0).random(1_000_000)\n"
    "for _ in range(100):\n"
    "    np.sqrt(np.exp(-x) + x * x).sum()\n"
)
"""A fixed numpy workload run as its own process next to each mission: its CPU time
tracks the machine's speed at that moment (a shared host's speed drifts), so that
mission times in its units compare across runs and machines."""


def bench_whole_mission(seeds: list[int], config: str = "armpa_ch7") -> list[dict]:
    """``armpa run`` (DE × DE) as a child process per seed: CPU, wall, peak RSS.

    Each mission is preceded by the :data:`YARDSTICK` process; the mission's CPU is also
    given in units of the yardstick's CPU measured just before it. The same seed is
    then flown with the planners reading the analytic current
    (``current_sampling = "exact"``) instead of its table, side by side.
    """
    cpu, wall, rss, stick, ratio, exact, saving = [], [], [], [], [], [], []
    one_thread = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
                  "MKL_NUM_THREADS": "1"}
    _bytecode_compiled()
    _warm_kernels()
    with tempfile.TemporaryDirectory() as tmp:
        exact_config = Path(tmp) / "exact.toml"
        exact_config.write_text('[loop]\ncurrent_sampling = "exact"\n')
        failed = []
        for seed in seeds:
            y = _child([sys.executable, "-c", YARDSTICK], env=one_thread)[0]
            try:
                c, w, r = _child(_run_args(seed, config, tmp))
                e = _child(_run_args(seed, str(exact_config), tmp))[0]
            except RuntimeError:  # a failed mission is reported, the benchmark goes on
                failed.append(seed)
                continue
            cpu.append(c)
            wall.append(w)
            rss.append(r)
            stick.append(y)
            ratio.append(c / y)
            exact.append(e)
            saving.append(e / c)
    note = f"failed seeds: {failed}" if failed else ""
    return [
        _row("whole mission", f"{config} CPU", "s CPU/mission", cpu, "≤ 6 s", note=note),
        _row("whole mission", f"{config} wall", "s wall/mission", wall),
        _row("whole mission", f"{config} peak RSS", "MB", rss, "≤ 300 MB"),
        _row("whole mission", "yardstick CPU (numpy workload before each mission)", "s CPU",
             stick),
        _row("whole mission", f"{config} CPU in yardstick units", "×", ratio),
        _row("whole mission", f"{config} CPU, planners on the analytic current", "s CPU/mission",
             exact, note="same seeds; the missions may take other decisions"),
        _row("whole mission", "CPU ratio analytic / table (same seed)", "×", saving),
    ]


def _mission_job(args: tuple[int, str, str]) -> float:
    seed, config, out = args
    return _child(_run_args(seed, config, out))[0]


def bench_parallel(seeds: list[int], config: str = "armpa_ch7", repeats: int = 1
                   ) -> list[dict]:
    """Mission throughput with 1 and 2 worker processes (missions per wall second).

    One worker flies the batch ``seeds``; two workers fly it twice over (the jobs
    interleaved, so each worker gets the same missions and the load is balanced:
    with a batch of unequal missions split once, the ratio would measure the
    imbalance rather than the parallel efficiency). The speed-up is the ratio of
    the throughputs, ``2·wall₁ / wall₂``.
    """
    ratios, w1s, w2s = [], [], []
    _bytecode_compiled()
    _warm_kernels()
    with tempfile.TemporaryDirectory() as tmp:
        jobs = [(s, config, tmp) for s in seeds]
        for _ in range(repeats):
            walls = {}
            for workers in (1, 2):
                batch = jobs if workers == 1 else [j for pair in zip(jobs, jobs, strict=True)
                                                   for j in pair]
                t = time.perf_counter()
                with ProcessPoolExecutor(workers) as pool:
                    list(pool.map(_mission_job, batch))
                walls[workers] = time.perf_counter() - t
            w1s.append(walls[1])
            w2s.append(walls[2])
            ratios.append(2.0 * walls[1] / walls[2])
    n = len(seeds)
    return [
        _row("parallel throughput", f"1 worker, {n} missions", "s wall", w1s),
        _row("parallel throughput", f"2 workers, {2 * n} missions (each worker the {n})",
             "s wall", w2s),
        _row("parallel throughput", "throughput speed-up (1 → 2 workers)", "×", ratios,
             "≥ 1.7×"),
    ]


def _armpa(*args: str) -> list[str]:
    """The installed ``armpa`` console script with ``args``, as a user types it."""
    from armpa_opt.core.resources import installed_script

    return [str(installed_script()), *args]


def bench_cold_cli(seeds: list[int]) -> list[dict]:
    """Commands as a user types them, one fresh process each (``farm-bench``-style, cold).

    The whole process's wall, CPU and peak RSS come from the operating system's
    accounting of the finished child; the solver's own CPU from its ``--json``
    row. Bytecode is compiled and the kernels are in numba's cache (as after the
    first run of an install; the ``numba`` case measures the very first).
    """
    _bytecode_compiled()
    _warm_kernels()
    walls: dict[str, list[float]] = {"help": [], "list": []}
    leg: dict[str, dict[str, list[float]]] = {
        s: {"wall": [], "cpu": [], "rss": [], "solver": []} for s in ("de", "nlp-ipopt")}
    for seed in seeds:
        walls["help"].append(_child(_armpa("--help"))[1])
        walls["list"].append(_child(_armpa("mission", "solvers"))[1])
        for solver, m in leg.items():
            cpu, wall, rss, out = _child_output(_armpa(
                "motion", "solve", "--solver", solver, "--scenario", "ch6-s2", "--seed",
                str(seed % 1000), "--json"))
            for key, value in zip(("wall", "cpu", "rss"), (wall, cpu, rss), strict=True):
                m[key].append(value)
            m["solver"].append(float(json.loads(out)["cpu_time"]))
    de, nlp = leg["de"], leg["nlp-ipopt"]
    return [
        _row("cold one-shot", "armpa --help", "s wall", walls["help"], "≤ 0.3 s"),
        _row("cold one-shot", "armpa mission solvers", "s wall", walls["list"], "≤ 0.3 s"),
        _row("cold one-shot", "motion solve de (ch6-s2): whole process", "s wall", de["wall"],
             "≤ 1.0 s"),
        _row("cold one-shot", "motion solve de: whole process CPU", "s CPU", de["cpu"]),
        _row("cold one-shot", "motion solve de: peak RSS", "MB", de["rss"]),
        _row("cold one-shot", "motion solve de: the solver's CPU (first call)", "s CPU",
             de["solver"], "≤ 0.35 s"),
        _row("cold one-shot", "motion solve nlp-ipopt: whole process", "s wall", nlp["wall"]),
        _row("cold one-shot", "motion solve nlp-ipopt: the solver's CPU (first call)",
             "s CPU", nlp["solver"], "≤ 1.5 s"),
    ]


def bench_threads(seeds: list[int], config: str = "armpa_ch7") -> list[dict]:
    """``armpa run`` with ``--threads 1`` and ``--threads 2``, alternating: wall and ratio.

    The same seed both ways (the same decisions: the costs are identical on any
    number of threads; the mission clock counts planning time, so wall time is the
    only thing that may differ).
    """
    _bytecode_compiled()
    _warm_kernels()
    one, two, ratio = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in seeds:
            w = {n: _child(_armpa("--threads", str(n), *_run_command(seed, config, tmp)))[1]
                 for n in (1, 2)}
            one.append(w[1])
            two.append(w[2])
            ratio.append(w[1] / w[2])
    return [
        _row("threads", f"armpa run ({config}), --threads 1", "s wall", one),
        _row("threads", f"armpa run ({config}), --threads 2", "s wall", two),
        _row("threads", "wall speed-up (1 → 2 threads)", "×", ratio, "≥ 1.7×"),
    ]


_FIRST_CALL = (
    "import time; from armpa_opt.motion.scenarios import build_scenario; "
    "p = build_scenario('ch6-s2', seed=1).problem(); t = time.process_time(); "
    "p.cost(p.straight()[None]); print(time.process_time() - t)"
)


_NUMBA_FLOOR = (
    "import time; t0 = time.perf_counter(); import numpy, numba; t1 = time.perf_counter(); "
    "import one_line; one_line.f(1.0); t2 = time.perf_counter(); print(t1 - t0, t2 - t1)"
)
_ONE_LINE = "import numba\n\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1.0\n"


def bench_numba_cold_warm(repeats: int = 1) -> list[dict]:
    """First path-cost call in a fresh process: empty numba cache (cold) vs cached (warm).

    Beside it, numba's own floor in a fresh process, which no kernel of ours can go
    below: importing numpy and numba, and the first call of a one-line function
    loaded from a warm disk cache (numba imports its compiler's registries then).
    """
    cold, warm, imports, floor = [], [], [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            for bucket in (cold, warm):
                out = subprocess.run([sys.executable, "-c", _FIRST_CALL], env=env,
                                     capture_output=True, text=True, check=True)
                bucket.append(float(out.stdout.strip().splitlines()[-1]))
            Path(cache, "one_line.py").write_text(_ONE_LINE)
            env["PYTHONPATH"] = cache
            for keep in (False, True):  # the first run compiles into the cache
                out = subprocess.run([sys.executable, "-c", _NUMBA_FLOOR], env=env,
                                     capture_output=True, text=True, check=True, cwd=cache)
                if keep:
                    a, b = map(float, out.stdout.strip().splitlines()[-1].split())
                    imports.append(a)
                    floor.append(b)
    return [
        _row("numba cold/warm", "cold (compile)", "s CPU first call", cold),
        _row("numba cold/warm", "warm (disk cache)", "s CPU first call", warm),
        _row("numba cold/warm", "fresh process: import numpy + numba", "s wall", imports),
        _row("numba cold/warm", "fresh process: first call of a one-line cached function",
             "s wall", floor),
    ]


# ---------------------------------------------------------------- the page
def machine_from_store(store_path: str | Path) -> dict[str, str]:
    """The machine and package versions a ``perf`` store's cells were measured on.

    Read from the cells' provenance, so the page states where its numbers were
    measured, not where the page was rebuilt; several machines are listed as such.
    """
    from armpa_opt.studies.store import Store

    seen: list[dict[str, str]] = []
    with Store.for_reading(store_path) as store:
        for cell in store.cells():
            prov = cell.provenance or {}
            if not prov:
                continue
            pkgs = prov.get("packages", {})
            info = {"platform": str(prov.get("platform", "?")),
                    "processor": str(prov.get("cpu", "?")), "cores": str(prov.get("cores", "?")),
                    "python": str(pkgs.get("python", "?")),
                    "armpa_opt": f"{prov.get('version', '?')} ({cell.code})"}
            for pkg in ("numpy", "scipy", "numba", "casadi", "pymoo", "ortools"):
                info[pkg] = str(pkgs.get(pkg, "not installed"))
            if info not in seen:
                seen.append(info)
    if not seen:
        return {"machine": "not recorded in the store"}
    if len(seen) == 1:
        return seen[0]
    return {f"machine {i + 1}": "; ".join(f"{k} {v}" for k, v in m.items())
            for i, m in enumerate(seen)}


# ---------------------------------------------------------------- study cells
CASES: dict[str, tuple[Callable[[int], list[dict]], str, str]] = {
    "path_cost": (lambda s: bench_path_cost([s]), "compiled", "µs/path"),
    "gridded_cost": (lambda s: bench_gridded_cost([s]), "ratio gridded / analytic", "×"),
    "motion": (lambda s: bench_motion([s], numpy_seeds=1), "compiled cost", "s CPU/leg"),
    "nlp": (lambda s: bench_nlp([s]), "default starts", "s CPU/leg"),
    "reference": (lambda s: bench_reference([s]), "front at 20 m", "s CPU/leg"),
    "mission": (lambda s: bench_mission([s]), "de", "s CPU/solve"),
    "decode": (lambda s: bench_decode([s], n=5000), "compiled", "routes/s"),
    "cpsat": (lambda s: bench_cpsat([s], time_limit=30.0), "milp-cpsat", "s wall"),
    "whole_mission": (lambda s: bench_whole_mission([s, s + 1]), "armpa_ch7 CPU",
                      "s CPU/mission"),
    "parallel": (lambda s: bench_parallel([s, s + 1]), "throughput speed-up (1 → 2 workers)",
                 "×"),
    "numba": (lambda s: bench_numba_cold_warm(), "cold (compile)", "s CPU first call"),
    "cold_cli": (lambda s: bench_cold_cli([s]), "motion solve de (ch6-s2): whole process",
                 "s wall"),
    "threads": (lambda s: bench_threads([s]), "wall speed-up (1 → 2 threads)", "×"),
}
"""Study cases (``studies/perf.toml``): the benchmark of each row for one seed, its
headline variant and unit."""


def list_cases() -> list[str]:
    """The case names a ``perf`` study cell may run."""
    return list(CASES)


def run_case(name: str, *, seed: int) -> dict:
    """One study cell: the rows of case ``name`` for one seed, and its headline number.

    Raises:
        ValueError: For an unknown case (the message lists the known ones).
    """
    if name not in CASES:
        raise ValueError(f"unknown perf case {name!r}; known: {', '.join(CASES)}")
    fn, headline, unit = CASES[name]
    seed = int(seed) % 2**31
    rows = fn(seed)
    top = next((r for r in rows if r["variant"] == headline), rows[0])
    return {"headline": top["median"], "headline_unit": unit, "rows": rows}


_PROVEN = re.compile(r"proven optimal in (\d+)/(\d+)$")


def rows_from_store(store_path: str | Path) -> list[dict]:
    """The benchmark rows of a ``perf`` study store: each row's values over every cell."""
    from armpa_opt.studies.store import Store

    merged: dict[tuple[str, str], dict] = {}
    with Store.for_reading(store_path) as store:
        for cell in store.cells():
            if cell.status != "ok":
                continue
            for r in cell.row.get("rows", []):
                key = (r["row"], r["variant"])
                if key not in merged:
                    merged[key] = {**r, "values": [], "notes": [], "proven": []}
                m = merged[key]
                m["values"] += r.get("values", [])
                counted = _PROVEN.match(r.get("note") or "")
                if counted:  # "proven optimal in a/b" adds up over the cells
                    m["proven"].append((int(counted[1]), int(counted[2])))
                elif r.get("note"):
                    m["notes"].append(r["note"])
    order = {name: i for i, name in enumerate(ROWS)}
    out = []
    for r in sorted(merged.values(), key=lambda r: order.get(r["row"], len(order))):
        note = "; ".join(dict.fromkeys(r.pop("notes")))
        proven = r.pop("proven")
        if proven:
            note = (f"proven optimal in {sum(a for a, _ in proven)}/"
                    f"{sum(b for _, b in proven)}")
        out.append({**r, **_stats(r["values"]), "note": note})
    return out


def _fmt(v: float) -> str:
    if v != v:  # nan
        return "–"
    a = abs(v)
    if a == 0:
        return "0"
    if a >= 1e4 or a < 1e-3:
        return f"{v:.3g}"
    return f"{v:.3g}" if a < 100 else f"{v:.0f}"


def render(rows: list[dict], info: dict[str, str], command: str = COMMAND) -> str:
    """The markdown page of ``rows``."""
    lines = [
        "# Performance",
        "",
        f"Regenerated with `{command}`"
        + (" (the smoke set: one seed, small sizes)." if "--quick" in command else "."),
        "Medians and",
        "interquartile ranges over seeds; each comparison was measured side by side in",
        "the same run and is given as a ratio. CPU times are process times; whole",
        "missions run as child processes measured by the operating system, their",
        "imports read from compiled bytecode (as after any install), after two untimed",
        "missions (a small one and one of the timed configuration, at a seed not timed)",
        "have put every compiled kernel in numba's cache. Each mission is",
        "preceded by a yardstick, a fixed numpy workload in a process of its own: on a",
        "shared machine, whose speed drifts, a mission's CPU in yardstick units compares",
        "across runs where its seconds do not.",
        "",
        "## Machine",
        "",
        ", ".join(f"{k}: {v}" for k, v in info.items()),
        "",
        "## Results",
        "",
        "| row | variant | median | IQR | unit | n | target | note |",
        "|---|---|---:|---|---|---:|---|---|",
    ]
    for r in rows:
        iqr = f"{_fmt(r['q1'])}–{_fmt(r['q3'])}" if r["n"] else "–"
        lines.append(f"| {r['row']} | {r['variant']} | {_fmt(r['median'])} | {iqr} | "
                     f"{r['unit']} | {r['n']} | {r.get('target', '')} | {r.get('note', '')} |")
    lines += ["", "## Targets against the measured medians", ""]
    for r in rows:
        if r.get("target"):
            met = _met(r)
            mark = "" if met is None else (" — met" if met else " — **not met**")
            lines.append(f"- {r['row']}, {r['variant']}: target {r['target']}; measured "
                         f"{_fmt(r['median'])} {r['unit']}{mark}")
    lines.append("")
    return "\n".join(lines)


def _met(r: dict) -> bool | None:
    """Whether a row's median meets its target (``≤ x`` or ``≥ x`` at its start)."""
    import re

    m = re.match(r"\s*([≤≥])\s*([0-9.e+-]+)", str(r.get("target", "")))
    if not m or r["n"] == 0:
        return None
    bound = float(m.group(2))
    return r["median"] <= bound if m.group(1) == "≤" else r["median"] >= bound
