"""Throughput of the vortex current field: points evaluated per second.

Usage: ``python benchmarks/bench_current.py [--points N] [--repeat R]``.
Evaluates the default world's multi-layer vortex field at N random points in
the 10 × 10 km × 100 m volume, once at a single time and once with a
different time per point, and prints the best of R runs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from armpa_opt.world import VortexCurrent


def main() -> None:
    """Run the benchmark and print points per second."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--vortices", type=int, default=6)
    parser.add_argument("--layers", type=int, default=3)
    args = parser.parse_args()

    field = VortexCurrent.random(n_vortices=args.vortices, n_layers=args.layers, seed=0)
    rng = np.random.default_rng(1)
    n = args.points
    pts = np.column_stack([rng.uniform(0, 10_000, n), rng.uniform(0, 10_000, n),
                           rng.uniform(0, 100, n)])
    per_point_t = rng.uniform(0, field.horizon, n)
    for label, t in (("one time", 1234.0), ("time per point", per_point_t)):
        best = np.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            field.velocity(pts, t)
            best = min(best, time.perf_counter() - t0)
        print(f"{label:>15}: {n:,} points in {best:.3f} s -> {n / best:,.0f} points/s "
              f"({args.vortices} vortices, {args.layers} layers, "
              f"{field.n_snapshots} snapshots)")


if __name__ == "__main__":
    main()
