"""Benchmark: metaheuristic gaps to the CP-SAT optimum on the book's networks.

For each of ``--seeds`` networks (30-50 nodes on the Whitsunday map, T_nabla =
3.42e4 s, seeds derived from one root), solve the orienteering objective with
CP-SAT to proven optimality and with every heuristic solver; report each
heuristic's mean and worst relative gap in W_R and its mean CPU time, CP-SAT's
time to optimality, and the decoder's throughput. Prints a Markdown table::

    python -m armpa_opt.mission.bench --seeds 10
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from armpa_opt.core.result import Status
from armpa_opt.core.rng import spawn_seeds
from armpa_opt.mission.decode import decode_batch
from armpa_opt.mission.generate import default_mission_map, generate_network
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers import get_solver

HEURISTICS = ("de", "pso", "bbo", "nsga2", "nsga3")


def decode_throughput(n_nodes: int, seed: int = 0, pop: int = 70, repeats: int = 30) -> float:
    """Decodes per second of :func:`decode_batch` on populations of ``pop`` keys."""
    net = generate_network(default_mission_map(), n_nodes=n_nodes, seed=seed)
    rng = np.random.default_rng(seed)
    X = rng.uniform(-100, 100, (repeats, pop, n_nodes))
    t0 = time.perf_counter()
    for x in X:
        decode_batch(net, x)
    return repeats * pop / (time.perf_counter() - t0)


def run(seeds: int, root: int, heuristics: tuple[str, ...], time_limit: float) -> str:
    """Run the benchmark and return the Markdown report."""
    map_ = default_mission_map()
    gaps: dict[str, list[float]] = {h: [] for h in heuristics}
    cpu: dict[str, list[float]] = {h: [] for h in heuristics}
    exact_t, sizes, unproven = [], [], 0
    for i, s in enumerate(spawn_seeds(root, seeds)):
        rng = np.random.default_rng(s)
        k = int(rng.integers(30, 51))
        net = generate_network(map_, n_nodes=k, seed=s)
        problem = MissionProblem(net)
        ref = get_solver("milp-cpsat").solve(problem, time_limit=time_limit)
        if ref.status is not Status.OPTIMAL:
            unproven += 1
            continue
        sizes.append(k)
        exact_t.append(ref.stats.wall_time)
        for h in heuristics:
            res = get_solver(h).solve(problem, seed=i)
            gaps[h].append((ref.objective - res.objective) / ref.objective)
            cpu[h].append(res.stats.cpu_time)
            if "pareto" in res.extra:  # also score the front's best-weight end
                front = [p["weight"] for p in res.extra["pareto"] if p["feasible"]]
                key = f"{h} (front max W)"
                gaps.setdefault(key, []).append((ref.objective - max(front)) / ref.objective)
                cpu.setdefault(key, []).append(res.stats.cpu_time)
    lines = [
        f"{len(sizes)} networks, {min(sizes)}-{max(sizes)} nodes, T_nabla = 3.42e4 s, "
        f"root seed {root}"
        + (f" ({unproven} not proven in {time_limit:g} s, skipped)" if unproven else ""),
        "",
        "| solver | mean gap | worst gap | mean CPU (s) |",
        "|---|---|---|---|",
    ]
    for h in gaps:
        g = np.array(gaps[h])
        lines.append(
            f"| {h} | {100 * g.mean():.2f} % | {100 * g.max():.2f} % | "
            f"{statistics.mean(cpu[h]):.2f} |"
        )
    lines += [
        "",
        f"CP-SAT time to proven optimality: median {statistics.median(exact_t):.2f} s, "
        f"max {max(exact_t):.2f} s (2 workers)",
        "",
        "Decoder throughput (populations of 70): "
        + ", ".join(f"{k} nodes {decode_throughput(k):,.0f}/s" for k in (40, 150)),
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="number of networks")
    ap.add_argument("--root", type=int, default=2024, help="root seed")
    ap.add_argument("--time-limit", type=float, default=300.0, help="CP-SAT limit per network")
    ap.add_argument("--solvers", default=",".join(HEURISTICS), help="comma-separated names")
    args = ap.parse_args(argv)
    print(run(args.seeds, args.root, tuple(args.solvers.split(",")), args.time_limit))


if __name__ == "__main__":
    main()
