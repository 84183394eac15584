"""The leg of a motion cell: a book scenario (chapter 6) or a Zermelo shear leg."""

from __future__ import annotations

from typing import Any

from armpa_opt.studies.tasks.base import CellInput

SCENARIO_KINDS = ("ch6-s1", "ch6-s2", "zermelo")
SCENARIO_OVERRIDES = ("noise_min", "noise_max", "expected_time", "speed", "current_steps",
                      "n_static", "n_buoyant")


def _load_motion_formulation(path: Any) -> Any:
    from armpa_opt.core.io import read_toml
    from armpa_opt.motion.scenarios import load_scenario_config, load_zermelo

    data = read_toml(path)
    if "scenario" in data:
        return load_scenario_config(path)
    if "leg" in data:  # a Zermelo leg file such as formulations/zermelo.toml
        return load_zermelo(path)
    return data


def scenario_problem(cell: CellInput, name: str, seed: int):
    """``(problem, instance, facts)`` of a book scenario leg with the cell's overrides."""
    from armpa_opt.core.resources import formulation_path
    from armpa_opt.motion.scenarios import DEFAULTS, ScenarioConfig, build_scenario

    base = DEFAULTS[name]
    if cell.formulation is not None:
        loaded = _load_motion_formulation(formulation_path(cell.formulation, "formulation"))
        if isinstance(loaded, ScenarioConfig) and loaded.name == name:
            base = loaded
    over = {k: cell.param(k) for k in SCENARIO_OVERRIDES if cell.param(k) is not None}
    if cell.param("noise") is not None:  # one noise level: the range collapses onto it
        over["noise_min"] = over["noise_max"] = float(cell.param("noise"))
    if "noise_max" in over and "noise_min" not in over:
        over["noise_min"] = min(base.noise_min, over["noise_max"])
    config = ScenarioConfig.model_validate({**base.model_dump(), **over})
    sc = build_scenario(config, seed)
    facts = {"scenario": name, "expected_time": sc.expected_time,
             "scenario_noise": sc.extra.get("noise")}
    return sc.problem(), f"scenario:{name},seed={seed}", facts


def zermelo_problem(cell: CellInput):
    """``(problem, instance, facts)`` of a Zermelo shear leg with the cell's parameters."""
    from armpa_opt.core.config import validate
    from armpa_opt.core.resources import formulation_path
    from armpa_opt.motion.scenarios import ZermeloConfig, ZermeloLeg, load_zermelo

    base = load_zermelo()  # the shipped formulations/zermelo.toml
    if cell.formulation is not None:
        loaded = _load_motion_formulation(formulation_path(cell.formulation, "formulation"))
        if isinstance(loaded, ZermeloLeg):
            base = loaded
    leg = base.config.leg
    p = {"speed": cell.param("speed", leg.speed), "k": cell.param("k", base.k),
         "distance": cell.param("distance", base.distance),
         "depth": cell.param("depth", leg.start[2])}
    p = {k: float(v) for k, v in p.items()}
    x0, y0 = leg.start[0], leg.start[1]
    zermelo = ZermeloLeg(validate(ZermeloConfig, {
        "leg": {"start": (x0, y0, p["depth"]), "goal": (x0 + p["distance"], y0, p["depth"]),
                "speed": p["speed"], "kinematics": leg.kinematics, "map": leg.map},
        "current": {"kind": "shear", "k": p["k"]},
    }, "zermelo"))
    problem = zermelo.problem(name="leg")
    instance = f"zermelo:V={p['speed']:g},k={p['k']:g},D={p['distance']:g}"
    return problem, instance, {"scenario": "zermelo", "zermelo_time": zermelo.reference_time}
