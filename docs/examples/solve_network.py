"""Solve one operation network exactly (CP-SAT) and with the book's DE, and print the gap.

Usage: python solve_network.py [OUTPUT_FOLDER]   (default: ./armpa-examples/solve_network)

Writes the two routes as pictures; prints W_R, route time and the DE's gap to the optimum.
"""

import sys
from pathlib import Path

from armpa_opt import generate_network, solve_mission
from armpa_opt.mission.generate import default_mission_map
from armpa_opt.mission.plot import save_route_plot

out = Path(sys.argv[1] if len(sys.argv) > 1 else "armpa-examples/solve_network")
out.mkdir(parents=True, exist_ok=True)

# 30 waypoints on the Whitsunday map; a budget of 1.6 x the fastest S-D route leaves
# some tasks out of reach, so the route has to choose
net = generate_network(30, seed=7)
net = net.replace(budget=round(1.6 * net.shortest_time()))
print(
    f"network: {net.n_nodes} waypoints, {net.n_edges} edges, {net.n_tasks} tasks, "
    f"T_nabla = {net.budget:.0f} s"
)

exact = solve_mission(net, "milp-cpsat", time_limit=60)
de = solve_mission(net, "de", seed=1, pop_size=70, iterations=100)  # the book's settings (5.5)

for r in (exact, de):
    m = r.metrics
    print(
        f"{r.solver:11s} {r.status.value:9s} W_R = {r.objective:8.2f}  "
        f"T_R = {m['route_time']:6.0f} s  nodes = {m['nodes']:2d}  CPU = {r.stats.cpu_time:.2f} s"
    )
    save_route_plot(
        out / f"route_{r.solver}.png",
        net,
        r.solution,
        map_=default_mission_map(),
        title=f"{r.solver}: W_R = {r.objective:.1f}",
    )

gap = (exact.objective - de.objective) / exact.objective
print(f"DE gap to the proven optimum: {100 * gap:.1f} %  (CP-SAT bound {exact.bound:.2f})")
print(f"wrote {out}/route_milp-cpsat.png, {out}/route_de.png")
