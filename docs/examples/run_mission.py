"""Run one closed-loop ARMPA mission (book chapter 7) and save Table 7.1 and Fig 7.8.

Usage: python run_mission.py [OUTPUT_FOLDER]   (default: ./armpa-examples/run_mission)

The world is the chapter-7 one (Whitsunday map, vortex current, uncertain obstacles
per leg); the network and the solvers' budgets are smaller than the book's so that
the run takes well under a minute. ``run_mission()`` without a config runs the full
chapter-7 mission (30-50 waypoints) instead.
"""

import sys
from pathlib import Path

from armpa_opt import run_mission
from armpa_opt.synchron.report import markdown_table

out = Path(sys.argv[1] if len(sys.argv) > 1 else "armpa-examples/run_mission")
out.mkdir(parents=True, exist_ok=True)

config = {
    "network": {"nodes_min": 15, "nodes_max": 15, "n_tasks": 12, "budget": 9000},
    "solvers": {
        "mission": "de",
        "motion": "de",
        "mission_options": {"pop_size": 40, "iterations": 50},
        "motion_options": {"pop_size": 30, "iterations": 30},
    },
    "loop": {"replan_iterations": 10},
}
result = run_mission(config, seed=3, figure=out / "fig_7_8.png")

print(markdown_table(result))
print(
    f"{'success' if result.success else 'FAILED: ' + result.message}: route "
    f"{' -> '.join(map(str, result.route))}"
)
print(
    f"weight {result.weight:.1f}, {result.tasks} tasks, T_R = {result.route_time:.0f} s of "
    f"{result.budget:.0f} s, {len(result.plans)} mission plan(s), {result.motion_replans} "
    f"motion re-plans, {result.collisions} collisions"
)
(out / "table_7_1.md").write_text(markdown_table(result) + "\n")
print(f"wrote {out / 'fig_7_8.png'}, {out / 'table_7_1.md'}")
