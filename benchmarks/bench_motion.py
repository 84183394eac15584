"""Benchmark the motion solvers side by side on seeded scenario-2 legs.

Every solver plans the same legs (chapter 6, scenario 2: Whitsunday map,
time-varying vortex current, uncertain static and buoyant obstacles) in one
process; the table reports each solver's median path time, collision-free and
feasible rates, median cost evaluations and median CPU time.

Usage::

    python benchmarks/bench_motion.py --legs 20 --figure docs/figures/motion_s2.png

``--pop`` and ``--iterations`` shrink the population solvers for a quick run.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from armpa_opt.core.rng import spawn_seeds
from armpa_opt.motion.scenarios import build_scenario
from armpa_opt.motion.solvers import REGISTRY, get_solver

POPULATION = ("de", "pso", "bbo", "scipy-de", "pymoo-de", "pymoo-pso")
DEFAULT_SOLVERS = (*POPULATION, "nlp-ipopt", "hybrid")


def make_solver(name: str, pop: int | None, iterations: int | None, starts: int | None):
    """The solver ``name`` with the benchmark's overrides."""
    over: dict = {}
    if name in POPULATION:
        if pop:
            over["pop_size"] = pop
        if iterations:
            over["iterations"] = iterations
    if name == "nlp-ipopt" and starts:
        over["n_starts"] = starts
    return get_solver(name, **over)


def run(legs: int, solvers: list[str], root: int, pop, iterations, starts) -> list[dict]:
    """Solve every leg with every solver; one row per (leg, solver)."""
    rows = []
    for i, seed in enumerate(spawn_seeds(root, legs)):
        sc = build_scenario("ch6-s2", seed % (2**31 - 1))
        problem = sc.problem()
        for name in solvers:
            r = make_solver(name, pop, iterations, starts).solve(problem, seed=seed)
            m = r.metrics
            rows.append({
                "leg": i, "solver": name, "status": r.status.value,
                "path_time": m.get("path_time", float("nan")),
                "collision_free": bool(m.get("collision_free", False)),
                "feasible": bool(m.get("feasible", False)),
                "evaluations": r.stats.evaluations, "cpu_time": r.stats.cpu_time,
            })
            print(f"leg {i:2d} {name:10s} {r.status.value:15s} "
                  f"T={rows[-1]['path_time']:8.1f} cf={rows[-1]['collision_free']!s:5s} "
                  f"evals={r.stats.evaluations:6d} cpu={r.stats.cpu_time:6.2f}",
                  file=sys.stderr, flush=True)
    return rows


def table(rows: list[dict], solvers: list[str]) -> str:
    """Markdown table of the per-solver summary."""
    lines = [
        "| solver | median T_℘ (s) | collision-free | feasible | median evaluations "
        "| median CPU (s) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name in solvers:
        rs = [r for r in rows if r["solver"] == name]
        if not rs:
            continue
        times = [r["path_time"] for r in rs if r["feasible"]] or [r["path_time"] for r in rs]
        lines.append(
            f"| {name} | {statistics.median(times):.1f} "
            f"| {sum(r['collision_free'] for r in rs)}/{len(rs)} "
            f"| {sum(r['feasible'] for r in rs)}/{len(rs)} "
            f"| {statistics.median(r['evaluations'] for r in rs):.0f} "
            f"| {statistics.median(r['cpu_time'] for r in rs):.2f} |"
        )
    return "\n".join(lines)


def figure(path: str, seed: int) -> None:
    """Scenario 2 solved by DE, PSO, BBO and the hybrid NLP (Figs 6.8, 6.9, 6.12)."""
    from armpa_opt.motion.plot import save_leg_figure

    sc = build_scenario("ch6-s2", seed)
    problem = sc.problem()
    results = {name: get_solver(name).solve(problem, seed=seed)
               for name in ("de", "pso", "bbo", "hybrid")}
    for name, r in results.items():
        print(f"figure: {name} {r.status.value} T={r.metrics['path_time']:.1f} "
              f"collision_free={r.metrics['collision_free']}", file=sys.stderr)
    save_leg_figure(problem, results, path, three_d=True,
                    title=f"scenario 2 (seed {seed}): T_ε = {sc.expected_time:.0f} s")


def main() -> None:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--legs", type=int, default=20)
    ap.add_argument("--seed", type=int, default=2024, help="root seed of the legs")
    ap.add_argument("--solvers", default=",".join(DEFAULT_SOLVERS))
    ap.add_argument("--pop", type=int, default=None, help="population override")
    ap.add_argument("--iterations", type=int, default=None, help="generations override")
    ap.add_argument("--starts", type=int, default=None, help="nlp-ipopt multistart size")
    ap.add_argument("--figure", default=None, help="also save the scenario-2 figure here")
    ap.add_argument("--figure-seed", type=int, default=1)
    args = ap.parse_args()
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()]
    for s in solvers:
        REGISTRY.get(s)
    if args.figure:
        figure(args.figure, args.figure_seed)
    t0 = time.perf_counter()
    rows = run(args.legs, solvers, args.seed, args.pop, args.iterations, args.starts)
    print(table(rows, solvers))
    print(f"\n{args.legs} legs, {time.perf_counter() - t0:.0f} s wall", file=sys.stderr)


if __name__ == "__main__":
    main()
