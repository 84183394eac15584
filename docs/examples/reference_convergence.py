"""Convergence of the reachability front under grid refinement (docs/motion.md).

Prints, for closed-form legs and for book scenario legs, the front's goal time at
three resolutions, the observed order and the Richardson-extrapolated limit, and
the closed form where there is one::

    python docs/examples/reference_convergence.py            # closed forms only
    python docs/examples/reference_convergence.py --scenarios  # and ch6 legs (minutes)
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.optimize import brentq

from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.motion.reachability import converge
from armpa_opt.motion.scenarios import build_scenario, load_zermelo
from armpa_opt.world import UniformCurrent, Vehicle

V = 2.5


def uniform_case():
    c, d = np.array([0.8, -0.5]), np.array([2400.0, 900.0])
    t_star = brentq(lambda T: np.linalg.norm(d - c * T) - V * T, 1e-6, 1e5, xtol=1e-12)
    p = make_leg_problem([0, 0, 30], [*d, 30], current=UniformCurrent(*c),
                         vehicle=Vehicle.point(V, 0.0, 100.0))
    return "uniform current", p, t_star


def main(scenarios: bool) -> None:
    z = load_zermelo()
    cases = [("Zermelo shear", z.problem(), z.reference_time), uniform_case()]
    rows = [(name, p, t, (80.0, 40.0, 20.0)) for name, p, t in cases]
    if scenarios:
        for name, seed in (("ch6-s1", 1), ("ch6-s2", 1), ("ch6-s2", 2)):
            rows.append((f"{name} seed {seed}", build_scenario(name, seed).problem(), None,
                         (40.0, 20.0, 10.0)))
    print("| leg | resolutions (m) | times (s) | order | limit (s) | closed form (s) |")
    print("|---|---|---|---:|---:|---:|")
    for name, p, t_star, res in rows:
        c = converge(p, res)
        times = " / ".join(f"{t:.2f}" for t in c.times)
        ref = "–" if t_star is None else f"{t_star:.2f}"
        print(f"| {name} | {' / '.join(f'{h:g}' for h in res)} | {times} | {c.order:.2f} | "
              f"{c.limit:.2f} | {ref} |", flush=True)


if __name__ == "__main__":
    main("--scenarios" in sys.argv[1:])
