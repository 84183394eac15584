"""ARMPA missions over seeds for several solver pairs (the chapter-7 Monte Carlo).

Usage::

    python benchmarks/bench_armpa.py --seeds 10 --pairs de:de milp-cpsat:nlp-ipopt pso:bbo \
        --out armpa-out/bench_armpa.jsonl

Each finished mission is appended to the JSONL file as one summary row, so an
interrupted run keeps what it did and a re-run skips the (pair, seed) rows it
already has. The aggregate table is printed in Markdown at the end.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from armpa_opt.synchron.config import build_mission, read_config


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=None, help="ARMPA TOML (default: built-in chapter 7)")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--pairs", nargs="+", default=["de:de", "milp-cpsat:nlp-ipopt", "pso:bbo"])
    ap.add_argument("--out", default="armpa-out/bench_armpa.jsonl")
    ap.add_argument(
        "--motion-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="motion solver setting for every pair, e.g. n_starts=1 (numbers parsed)",
    )
    args = ap.parse_args()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if out.exists():
        for line in out.read_text().splitlines():
            r = json.loads(line)
            done.add((r["mission_solver"], r["motion_solver"], r["seed"]))
    cfg = read_config(args.config)
    if args.motion_option:
        opts = dict(cfg.solvers.motion_options)
        for item in args.motion_option:
            key, _, value = item.partition("=")
            opts[key] = json.loads(value) if value[:1].isdigit() or value[:1] == "-" else value
        cfg = cfg.model_copy(
            update={"solvers": cfg.solvers.model_copy(update={"motion_options": opts})}
        )
    for pair in args.pairs:
        mission, motion = pair.split(":")
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            if (mission, motion, seed) in done:
                continue
            _, _, harness = build_mission(
                cfg, seed=seed, mission_solver=mission, motion_solver=motion
            )
            res = harness.run(seed=seed)
            row = res.summary()
            with out.open("a") as fh:
                fh.write(json.dumps(row) + "\n")
            print(
                f"{pair} seed {seed}: success={res.success} T_R={res.route_time:.0f} "
                f"replans={res.mission_replans}/{res.motion_replans} "
                f"cpu={res.cpu_mission:.1f}+{res.cpu_motion:.1f}",
                flush=True,
            )
    print(table([json.loads(x) for x in out.read_text().splitlines()]))


def table(rows: list[dict]) -> str:
    """Markdown aggregate per solver pair."""
    lines = [
        "| mission × motion | runs | success | mean weight | mean tasks | mean T_R/T_∇ | "
        "mission re-plans | motion re-plans | collisions | CPU mission (s) | CPU motion (s) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    pairs = sorted({(r["mission_solver"], r["motion_solver"]) for r in rows})
    for m, n in pairs:
        rs = [r for r in rows if (r["mission_solver"], r["motion_solver"]) == (m, n)]

        def mean(k: str, rs: list[dict] = rs) -> float:
            return statistics.fmean(r[k] for r in rs)

        lines.append(
            f"| {m} × {n} | {len(rs)} | {sum(r['success'] for r in rs) / len(rs):.0%} | "
            f"{mean('weight'):.1f} | {mean('tasks'):.1f} | "
            f"{statistics.fmean(r['route_time'] / r['budget'] for r in rs):.3f} | "
            f"{mean('mission_replans'):.1f} | {mean('motion_replans'):.1f} | "
            f"{sum(r['collisions'] for r in rs)} | {mean('cpu_mission'):.1f} | "
            f"{mean('cpu_motion'):.1f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
