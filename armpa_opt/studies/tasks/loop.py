"""Closed-loop cells: one whole ARMPA mission (book ch. 7), and the performance benchmark."""

from __future__ import annotations

from typing import Any

from armpa_opt.core.errors import ConfigError
from armpa_opt.studies.tasks.base import (
    TASKS,
    CellInput,
    StudyTask,
    check_formulation,
    check_levels,
    check_options,
    check_solver_names,
    levels,
)


def _pair(cell: CellInput) -> tuple[str | None, str | None]:
    pair = cell.param("pair")
    if pair is not None:
        mission, _, motion = str(pair).partition(":")
        return mission, motion
    return cell.param("mission_solver"), cell.param("motion_solver")


def _loop_overrides(text: Any) -> dict[str, Any]:
    """``'key=value; key=value'`` of the ``loop`` factor as a dict (``''``/``'default'``: none).

    Values are TOML literals, as those of ``--set`` (``true``, ``120``, ``still_water``).
    """
    from armpa_opt.core.config import parse_assignments

    text = str(text or "").strip()
    if text in ("", "default"):
        return {}
    return parse_assignments(text.split(";"), "factors.loop")


def _with_loop(loop: Any, updates: dict[str, Any]) -> Any:
    """The ``[loop]`` section with ``updates`` applied and validated."""
    from armpa_opt.core.config import validate

    unknown = sorted(set(updates) - set(type(loop).model_fields))
    if unknown:
        raise ConfigError("factors.loop", f"unknown [loop] key(s) {', '.join(unknown)}; known: "
                          f"{', '.join(type(loop).model_fields)}")
    return validate(type(loop), {**loop.model_dump(), **updates})


def _read_config(path: Any) -> Any:
    from armpa_opt.synchron.config import read_config

    return read_config(path)


@TASKS.register("mission_run")
class MissionRun(StudyTask):
    """One simulated ARMPA mission from the cell seed (world, network and run).

    Solver settings: ``[settings."mission:NAME"]`` and ``[settings."motion:NAME"]``
    over the formulation's options for that solver.
    """

    factors = {
        "pair": "'MISSION:MOTION' solver pair, e.g. 'de:de'",
        "mission_solver": "mission solver (instead of pair)",
        "motion_solver": "motion solver (instead of pair)",
        "concurrent": "plan the next leg while flying the current one",
        "loop": "overrides of [loop], 'key=value; key=value' (e.g. 'edge_times=still_water')",
        "budget": "T_nabla, s",
        "nodes_min": "fewest waypoints of the drawn network",
        "nodes_max": "most waypoints of the drawn network",
    }
    metrics = {
        "success": "mission ended at D within T_nabla, collision-free",
        "route_time": "T_R, s", "budget": "T_nabla, s", "remaining": "T_nabla - T_R, s",
        "route_ratio": "T_R / T_nabla", "nodes": "waypoints flown", "tasks": "tasks done",
        "weight": "W_R", "mission_replans": "mission re-plans",
        "motion_replans": "in-leg motion re-plans", "collisions": "collisions",
        "cpu_mission": "CPU time of the mission layer, s",
        "cpu_motion": "CPU time of the motion layer, s",
        "cpu_total": "cpu_mission + cpu_motion, s",
        "wall_time": "simulated mission's wall time, s",
        "waiting_time": "time waiting for a plan, s", "total_cost": "C_nabla (7-3)",
        "late_legs": "legs later than T_eps", "failed_legs": "legs not made good",
        "fallbacks": "fallbacks to the fastest way to D",
        "planning_wait": "planning time counted in the mission clock (7-2), s",
    }

    @classmethod
    def check(cls, spec: Any) -> None:
        from armpa_opt.mission.solvers import REGISTRY as MISSION
        from armpa_opt.motion.solvers import REGISTRY as MOTION

        check_options(spec, cls)
        cfg = check_formulation(spec, _read_config, required=True)
        for level in levels(spec, "loop"):
            if cfg is not None:
                _with_loop(cfg.loop, _loop_overrides(level))
            else:
                _loop_overrides(level)
        check_solver_names(spec, "mission_solver", MISSION)
        check_solver_names(spec, "motion_solver", MOTION)
        for i, pair in enumerate(levels(spec, "pair")):
            mission, sep, motion = str(pair).partition(":")
            if not sep or mission not in MISSION or motion not in MOTION:
                raise ConfigError(f"factors.pair[{i}]", f"must be 'MISSION:MOTION' with "
                                  f"registered solvers, got {pair!r} (mission: "
                                  f"{', '.join(MISSION)}; motion: {', '.join(MOTION)})")
        for key, table in spec.settings.items():
            layer, _, solver = key.partition(":")
            registry = {"mission": MISSION, "motion": MOTION}.get(layer)
            if registry is None or solver not in registry:
                raise ConfigError(f"settings.{key}", "must be 'mission:NAME' or 'motion:NAME' "
                                  "with a registered solver")
            registry.build(solver, table, where=f"settings.{key}")

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        from armpa_opt.core.resources import formulation_path
        from armpa_opt.synchron.config import build_mission

        path = formulation_path(cell.formulation, option="formulation")
        cfg = _read_config(path)
        mission, motion = _pair(cell)
        mission = mission or cfg.solvers.mission
        motion = motion or cfg.solvers.motion
        solvers = cfg.solvers.model_copy(update={
            "mission": mission,
            "motion": motion,
            "mission_options": {
                **(cfg.solvers.mission_options if mission == cfg.solvers.mission else {}),
                **cell.settings.get(f"mission:{mission}", {}),
            },
            "motion_options": {
                **(cfg.solvers.motion_options if motion == cfg.solvers.motion else {}),
                **cell.settings.get(f"motion:{motion}", {}),
            },
        })
        network = cfg.network.model_copy(update={
            k: cell.param(k) for k in ("budget", "nodes_min", "nodes_max")
            if cell.param(k) is not None})
        loop = cfg.loop
        if cell.param("concurrent") is not None:
            loop = loop.model_copy(update={"concurrent": bool(cell.param("concurrent"))})
        if cell.param("loop") is not None:
            loop = _with_loop(loop, _loop_overrides(cell.param("loop")))
        cfg = cfg.model_copy(update={"solvers": solvers, "network": network, "loop": loop})
        _, _, harness = build_mission(cfg, seed=cell.seed, base_dir=path.parent)
        result = harness.run(seed=cell.seed)
        from armpa_opt.synchron.result import mission_row

        row = mission_row(result, instance=f"formulation:{path.stem},seed={cell.seed}",
                          config=cfg)
        row["route_ratio"] = result.route_time / result.budget
        row["cpu_total"] = result.cpu_mission + result.cpu_motion
        return row


def _perf_module() -> Any:
    from armpa_opt.studies.tasks import perf_cases

    return perf_cases


@TASKS.register("perf")
class Perf(StudyTask):
    """One case of the performance benchmark (:mod:`armpa_opt.studies.tasks.perf_cases`).

    The module provides ``run_case(name, *, seed) -> dict`` (one row) and
    ``list_cases() -> list[str]``.
    """

    factors = {"case": "benchmark case name (perf_cases.list_cases())"}
    required = ("case",)
    metrics = None

    @classmethod
    def check(cls, spec: Any) -> None:
        check_options(spec, cls)
        known = _perf_module().list_cases()
        check_levels(spec, "case", lambda case: case in known,
                     lambda case: f"unknown perf case {case!r}; known: {', '.join(known)}")

    @classmethod
    def run(cls, cell: CellInput) -> dict[str, Any]:
        row = _perf_module().run_case(cell.param("case"), seed=cell.seed)
        return dict(row)

    @classmethod
    def docs_page(cls, store_path: Any) -> tuple[str, str]:
        """``docs/performance.md``: the store's rows and the machine they were measured on."""
        perf = _perf_module()
        return "performance.md", perf.render(perf.rows_from_store(store_path),
                                             perf.machine_from_store(store_path))

