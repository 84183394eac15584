"""Plan one leg through a vortex current with the book's DE and with IPOPT (CasADi).

Usage: python plan_leg.py [OUTPUT_FOLDER]   (default: ./armpa-examples/plan_leg)

Prints travel time, length and feasibility of both paths and writes a figure with
the plan view (map, current, paths) and the surge/sway/yaw-rate profiles.
"""

import sys
from pathlib import Path

from armpa_opt import solve_leg
from armpa_opt.motion.plot import save_leg_figure
from armpa_opt.motion.problem import make_leg_problem
from armpa_opt.world import Vehicle, VortexCurrent

out = Path(sys.argv[1] if len(sys.argv) > 1 else "armpa-examples/plan_leg")
out.mkdir(parents=True, exist_ok=True)

# open water, six Lamb-Oseen vortices peaking at 1 m/s against a 2.5 m/s vehicle (6-2);
# horizon=0 keeps the field steady (a time-varying one makes IPOPT's model much larger)
window = (0.0, 4000.0, 0.0, 4000.0)
current = VortexCurrent.random(window, n_vortices=6, speed_max=1.0, horizon=0.0, seed=3)
start, goal = (300.0, 400.0, 20.0), (3600.0, 3500.0, 20.0)
problem = make_leg_problem(start, goal, current=current, vehicle=Vehicle(), name="vortex leg")
straight = problem.distance / problem.speed
print(f"leg of {problem.distance:.0f} m; in still water it would take {straight:.0f} s")

results = {
    "de": solve_leg(problem, solver="de", seed=0, pop_size=60, iterations=60),
    "nlp-ipopt": solve_leg(problem, solver="nlp-ipopt", seed=0, n_starts=3),
}
for name, r in results.items():
    m = r.metrics
    print(
        f"{name:9s} {r.status.value:15s} T = {m['path_time']:6.0f} s  L = {m['length']:5.0f} m  "
        f"feasible = {m['feasible']}  CPU = {r.stats.cpu_time:.2f} s"
    )

save_leg_figure(problem, results, out / "leg.png", title="one leg through a vortex current")
print(f"wrote {out / 'leg.png'}")
