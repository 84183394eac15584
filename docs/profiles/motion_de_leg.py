"""Where a motion DE leg's time goes (ch6-s2, book settings): pyinstrument + the path cost split."""
import time, numpy as np
from pyinstrument import Profiler
from armpa_opt.motion.scenarios import build_scenario
from armpa_opt.motion.solvers import get_solver
from armpa_opt.motion import _fastcost as F
from armpa_opt.world.current import NoCurrent
from armpa_opt.world.obstacles import ObstacleSet
seeds = (1, 2, 3, 4, 5)
probs = {s: build_scenario("ch6-s2", seed=s).problem() for s in seeds}
de = get_solver("de")
de.solve(probs[1], seed=0)
print("CPU per DE solve (book settings, 24 120 path evaluations):")
for s in seeds:
    c = time.process_time(); r = de.solve(probs[s], seed=1); c = time.process_time() - c
    print(f"  seed {s}: {c:.3f} s, {r.stats.evaluations} evaluations, {1e6 * c / r.stats.evaluations:.1f} us per path")
pr = Profiler(interval=0.0005); pr.start()
for k in range(3):
    de.solve(probs[2], seed=k)
pr.stop()
print()
print(pr.output_text(unicode=False, show_all=False))
rng = np.random.default_rng(0)
def per_path(p, X, reps=40):
    F.path_costs(p, X)
    c = time.process_time()
    for _ in range(reps):
        F.path_costs(p, X)
    return (time.process_time() - c) / reps / len(X) * 1e6
print("Fused path cost per path (us, population of 120 uniform in the window), by what it evaluates:")
print("  seed  vortices  full  no-obstacles  no-map  still-water  still+no-map+no-obstacles")
for s in seeds:
    p = probs[s]
    X = rng.uniform(p.lower, p.upper, (120, p.n_var))
    nv = F._tables(p)[1][1].shape[2]
    row = [per_path(p, X), per_path(p.replace(obstacles=ObstacleSet()), X), per_path(p.replace(grid=None), X),
           per_path(p.replace(current=NoCurrent()), X),
           per_path(p.replace(current=NoCurrent(), grid=None, obstacles=ObstacleSet()), X)]
    print(f"  {s:4d}  {nv:8d}  " + "  ".join(f"{v:5.1f}" for v in row))
