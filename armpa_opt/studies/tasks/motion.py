"""Motion-layer cells: one leg (a book scenario or a Zermelo shear leg), one solver."""

from __future__ import annotations

from typing import Any

from armpa_opt.studies.tasks.base import (
    TASKS,
    CellInput,
    StudyTask,
    check_choices,
    check_solver_task,
    metric_row,
    solve_cell,
    solver_factors,
)
from armpa_opt.studies.tasks.motion_legs import (
    SCENARIO_KINDS,
    SCENARIO_OVERRIDES,
    _load_motion_formulation,
    scenario_problem,
    zermelo_problem,
)


@TASKS.register("motion_leg")
class MotionLeg(StudyTask):
    """Plan one leg with a motion solver: a seeded book scenario or a Zermelo leg."""

    factors = {
        "scenario": "ch6-s1, ch6-s2 (drawn from the cell seed) or zermelo (closed form)",
        **solver_factors("motion"),
        **{k: f"scenario override: {k}" for k in SCENARIO_OVERRIDES},
        "noise": "the current's random-walk noise (noise_min = noise_max)",
        "k": "Zermelo shear rate, 1/s",
        "distance": "Zermelo leg length D, m",
        "depth": "Zermelo leg depth, m",
    }
    required = ("scenario", "solver")
    metrics = {
        "solve_status": "the solver's status",
        "objective_value": "the solver's objective",
        "path_time": "path time T_p, s",
        "length": "path length, m",
        "cost": "cost of (6-x) with penalties",
        "collision_free": "no coast or obstacle violation",
        "feasible": "every constraint met",
        "violation_depth": "depth violation", "violation_surge": "surge violation",
        "violation_sway": "sway violation", "violation_yaw_rate": "yaw-rate violation",
        "violation_coast": "coast violation", "violation_obstacle": "obstacle violation",
        "violation_ground_speed": "ground-speed violation",
        "min_clearance_coast": "m", "min_clearance_obstacles": "m",
        "max_surge": "m/s", "max_abs_sway": "m/s", "max_abs_yaw_rate": "rad/s",
        "wall_time": "s", "cpu_time": "s", "iterations": "iterations",
        "evaluations": "cost evaluations", "history": "best cost per iteration (list)",
        "expected_time": "T_eps of the scenario, s",
        "below_expected": "path_time <= T_eps",
        "scenario_noise": "the current's random-walk noise drawn for this leg",
        "zermelo_time": "closed-form minimum time, s",
        "time_ratio": "path_time / zermelo_time",
        "profiles": "surge, sway and yaw rate along the path with their limits (Fig 6.12)",
        "path": "the path's x, y (and the obstacles at departure, the ends) (Figs 6.8-6.9)",
        "homotopy": "side of each obstacle, vortex core and island the path passes "
                    "(motion.homotopy.signature)",
        "grid_time": "reachability: the front's arrival time at the goal, s (unpolished)",
        "unpolished_time": "reachability: the same as grid_time, s",
        "fit_time": "reachability: time of the spline fitted to the front's route, s",
        "grid_resolution": "reachability: node spacing of the front, m",
        "front_cpu_time": "reachability: CPU time of the front alone, s",
        "n_ctrl": "free control points of the path's spline",
        "reference_source": "reachability: 'route' (polished from the front's route) or "
                            "'straight' (the route could not be flown)",
        "front": "reachability: the arrival-time field, thinned, for the figure",
    }

    @classmethod
    def check(cls, spec: Any) -> None:
        from armpa_opt.motion.solvers import REGISTRY

        check_solver_task(spec, cls, REGISTRY, loader=_load_motion_formulation)
        check_choices(spec, "scenario", SCENARIO_KINDS)

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        from armpa_opt.core.rng import spawn_seeds
        from armpa_opt.motion.solvers import REGISTRY

        leg_seed, solver_seed = spawn_seeds(cell.seed, 2)
        name = cell.param("scenario")
        if name == "zermelo":
            problem, instance, facts = zermelo_problem(cell)
        else:
            problem, instance, facts = scenario_problem(cell, name, leg_seed)
        result, row = solve_cell(cell, REGISTRY, cell.param("solver"), problem, layer="motion",
                                 instance=instance, seed=solver_seed,
                                 time_limit=cell.param("time_limit"),
                                 problem_facts={"objective": problem.objective})
        row.update(facts)
        row["history"] = list(result.stats.history)
        t = row.get("path_time")
        if t is not None and "expected_time" in facts:
            row["below_expected"] = bool(t <= facts["expected_time"])
        if t is not None and "zermelo_time" in facts:
            row["time_ratio"] = t / facts["zermelo_time"]
        if result.solution is not None:
            from armpa_opt.motion.homotopy import signature

            row.update(path_figures(problem, result.solution))
            row["homotopy"] = signature(problem, result.solution.points)
        if "front" in result.extra:
            row["front"] = thin_front(result.extra["front"])
        return metric_row(row)

    @classmethod
    def report_sections(cls, df: Any, spec: Any, fig_dir: Any) -> list[str]:
        from armpa_opt.studies.tasks.reference_report import sections

        return sections(df, spec, fig_dir)


FRONT_CELLS = 48
"""Nodes a side kept of a reference's arrival-time field in the store."""


def thin_front(front: Any) -> dict[str, Any]:
    """The arrival times of a front on at most ``FRONT_CELLS`` nodes a side (s from t0)."""
    import numpy as np

    ny, nx = front.arrival.shape
    step = max(1, int(np.ceil(max(ny, nx) / FRONT_CELLS)))
    a = front.arrival[::step, ::step] - front.t0
    return {"x": [float(v) for v in front.x[::step]], "y": [float(v) for v in front.y[::step]],
            "t": [[round(float(v), 1) if np.isfinite(v) else None for v in row] for row in a]}


PROFILE_POINTS = 60
"""Points kept of a path's profiles and outline for the study figures."""


def path_figures(problem: Any, path: Any) -> dict[str, Any]:
    """The ``profiles`` and ``path`` metrics of a planned path, thinned for the store."""
    import numpy as np

    from armpa_opt.motion.metrics import profiles

    prof = profiles(problem, path)
    length = float(prof["s"][-1]) if len(prof["s"]) else 1.0

    def thin(a: Any) -> list[float]:
        a = np.asarray(a, dtype=float)
        idx = np.unique(np.linspace(0, len(a) - 1, min(PROFILE_POINTS, len(a))).astype(int))
        return [round(float(v), 6) for v in a[idx]]

    def limit(v: Any) -> float | None:
        v = float(v)
        return v if np.isfinite(v) else None

    t0 = float(path.times[0])
    obstacles = [[*map(float, np.asarray(o.centre_at(t0))[:2]), float(o.radius_at(t0))]
                 for o in problem.obstacles]
    return {
        "profiles": {
            "s": thin(prof["s"] / max(length, 1e-9)),
            "surge": thin(prof["surge"]), "sway": thin(prof["sway"]),
            "s_yaw": thin(prof["s"][1:] / max(length, 1e-9)),
            "yaw_rate": thin(prof["yaw_rate"]),
            "u_max": limit(prof["u_max"]), "sway_max": limit(prof["sway_max"]),
            "yaw_rate_max": limit(prof["yaw_rate_max"]),
        },
        "path": {
            "x": thin(path.points[:, 0]), "y": thin(path.points[:, 1]),
            "start": [float(v) for v in problem.start[:2]],
            "goal": [float(v) for v in problem.goal[:2]],
            "obstacles": obstacles,
            "land": _coarse_land(problem.grid),
        },
    }


def _coarse_land(grid: Any, cells: int = 80) -> dict[str, Any] | None:
    """The leg window's non-water cells, at most ``cells`` a side (any of a block) for a figure."""
    import numpy as np

    from armpa_opt.world.grid import WATER_MIN

    if grid is None:
        return None
    ny, nx = grid.shape
    step = max(1, int(np.ceil(max(ny, nx) / cells)))
    v = np.asarray(grid.values) < WATER_MIN
    pad = np.pad(v, ((0, (-ny) % step), (0, (-nx) % step)))
    pooled = pad.reshape(pad.shape[0] // step, step, pad.shape[1] // step, step).max(axis=(1, 3))
    return {"extent": [float(e) for e in grid.extent],
            "rows": ["".join("1" if c else "0" for c in row) for row in pooled]}
