"""The top-level functions of :mod:`armpa_opt`: thin wrappers over the layers' registries.

``generate_network`` and ``solve_mission`` for the mission layer, ``prepare_leg``
and ``solve_leg`` for the motion layer, ``load_world``, ``extract_map``,
``cluster_map_image`` and ``export_current`` for the operating field, and
``run_mission`` for the closed ARMPA loop. Solver settings are keyword
arguments validated by the solver's own configuration, so a misspelt setting
is a :class:`~armpa_opt.core.errors.ConfigError` that names it.

The ``armpa`` command is a shell over these functions: it parses its options,
calls them and prints. Where an error names an argument, ``names`` (if the
function takes it) says what to call it instead, e.g. ``{"start": "--start"}``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from armpa_opt.core.errors import ConfigError, InputError

if TYPE_CHECKING:
    from armpa_opt.core.result import SolveResult
    from armpa_opt.mission.network import OperationNetwork
    from armpa_opt.mission.problem import MissionProblem
    from armpa_opt.mission.solvers.base import MissionSolver
    from armpa_opt.motion.problem import LegProblem
    from armpa_opt.motion.solvers.base import MotionSolver
    from armpa_opt.synchron.config import ArmpaConfig
    from armpa_opt.synchron.events import Event
    from armpa_opt.synchron.harness import Synchron
    from armpa_opt.synchron.result import MissionResult
    from armpa_opt.world.config import CurrentConfig
    from armpa_opt.world.current import CurrentField
    from armpa_opt.world.grid import GridMap
    from armpa_opt.world.obstacles import ObstacleSet
    from armpa_opt.world.vehicle import Vehicle
    from armpa_opt.world.world import World

__all__ = ["CurrentExport", "PreparedLeg", "PreparedMission", "cluster_map_image",
           "export_current", "extract_map", "generate_network", "load_config", "load_network",
           "load_world", "prepare_leg", "prepare_mission", "run_mission", "solve_leg",
           "solve_mission"]


def _namer(names: Mapping[str, str] | None, **defaults: str) -> Callable[[str], str]:
    """What error messages call an argument: ``names[arg]``, ``defaults[arg]`` or ``arg``."""
    words = {**defaults, **(names or {})}
    return lambda argument: words.get(argument, argument)


def generate_network(
    n_nodes: int = 40,
    *,
    seed: int | None = 0,
    budget: float | None = None,
    map_: GridMap | None = None,
    **settings: Any,
) -> OperationNetwork:
    """Draw a seeded operation network: waypoints in water, a sparse graph, tasks on edges.

    Args:
        n_nodes: Number of waypoints k (book: 30-50).
        seed: Seed of the draw; the same seed gives the same network.
        budget: Available time T_nabla in seconds (default: the book's 34 200 s).
        map_: The map whose open water holds the waypoints (default: the real
            Whitsunday map, 10 x 10 km).
        **settings: Further fields of :class:`armpa_opt.mission.NetworkConfig`
            (``n_tasks``, ``neighbours_mean``, ``keep_land_edges``, ``speed``, ...).

    Returns:
        The network, an :class:`~armpa_opt.mission.OperationNetwork`.

    Raises:
        ConfigError: For an unknown setting or an out-of-range value.

    Examples:
        >>> from armpa_opt import generate_network
        >>> net = generate_network(12, seed=3, budget=5000, n_tasks=8)
        >>> net.n_nodes, net.n_tasks, net.budget
        (12, 8, 5000.0)
        >>> bool((generate_network(12, seed=3, budget=5000, n_tasks=8).edges == net.edges).all())
        True
    """
    from dataclasses import fields

    from armpa_opt.mission.generate import NetworkConfig
    from armpa_opt.mission.generate import generate_network as _generate

    known = {f.name for f in fields(NetworkConfig)} - {"n_nodes"}
    unknown = sorted(set(settings) - known)
    if unknown:
        raise ConfigError(unknown[0], f"not a network setting; known: {', '.join(sorted(known))}")
    if budget is not None:
        settings["budget"] = budget
    return _generate(map_, n_nodes=n_nodes, seed=seed, **settings)


def load_network(
    source: str | Path, *, budget: float | None = None, endpoints: str | None = None,
    option: str = "network",
) -> OperationNetwork:
    """An operation network from a file or a bundled instance's name, by the file's kind.

    Args:
        source: A network JSON (from ``armpa mission generate``), an OPLib/TSPLIB
            orienteering file (``.oplib``, ``.tsp``: a depot tour), an orienteering
            text file (``Tmax P`` / ``x y score``), or the name of a bundled instance
            (``tsiligirides_1``, ``chao_diamond_64``, ``kroA150-gen3``, ...).
        budget: Replaces the instance's T_nabla (seconds, or its cost limit).
        endpoints: Start/end of an orienteering text instance (``first-last``,
            ``first-second``; default by name: Chao's are ``first-second``).
        option: The name the error messages give ``source`` (e.g. ``--network``).

    Raises:
        InputError: If the file is missing or malformed, or no instance has the name.
    """
    from armpa_opt.mission.io import load_network as _load_network
    from armpa_opt.mission.io import load_orienteering
    from armpa_opt.mission.tsplib import SUFFIXES

    path = _instance_file(source, option)
    if path.suffix.lower() == ".json" or path.suffix.lower() in SUFFIXES:
        return _load_network(path, budget=budget)
    return load_orienteering(path, budget=budget, endpoints=endpoints)


def _instance_file(source: str | Path, option: str) -> Path:
    """The file of ``source``: an existing file, or a bundled instance of that name."""
    from armpa_opt.mission.io import builtin_orienteering
    from armpa_opt.mission.tsplib import oplib_path

    p = Path(source)
    if p.is_file():
        return p
    if p.is_dir():
        raise InputError(f"{option} {source}: is a folder; give an instance file")
    if "/" in str(source) or "\\" in str(source) or p.suffix not in ("", ".txt", ".oplib"):
        raise InputError(f"{option} {source}: file does not exist")
    try:
        return builtin_orienteering(p.stem)
    except InputError as exc:
        try:
            return oplib_path(p.stem)
        except InputError as exc2:
            raise InputError(f"{option} {source}: file does not exist; {exc}; {exc2}"
                             ) from None


def _mission_problem(
    network: OperationNetwork | MissionProblem | str | Path, objective: str
) -> MissionProblem:
    from armpa_opt.mission.network import OperationNetwork
    from armpa_opt.mission.problem import MissionProblem

    if isinstance(network, MissionProblem):
        if objective != network.objective:
            return MissionProblem(network.network, objective=objective, phi=network.phi)
        return network
    if isinstance(network, str | Path):
        network = load_network(network)
    if not isinstance(network, OperationNetwork):
        raise InputError(
            f"network: expected an OperationNetwork, a MissionProblem or a file path, "
            f"got {type(network).__name__}"
        )
    return MissionProblem(network, objective=objective)


def solve_mission(
    network: OperationNetwork | MissionProblem | str | Path,
    solver: str | MissionSolver = "de",
    *,
    objective: str = "orienteering",
    seed: int | None = None,
    time_limit: float | None = None,
    **settings: Any,
) -> SolveResult:
    """Plan a route on an operation network with a registered mission solver.

    Args:
        network: The network, a :class:`~armpa_opt.mission.MissionProblem`, or a file
            (network JSON, or an orienteering instance ``Tmax P`` / ``x y score``).
        solver: Registry name: ``de``, ``pso``, ``bbo``, ``nsga2``, ``nsga3``,
            ``milp-cpsat``, ``milp-mip``, ``milp-cvxpy``, ``knapsack-bound``,
            ``brute-force`` (``armpa mission solvers`` lists them), or a solver
            instance already configured (then no ``settings``).
        objective: ``"orienteering"`` (maximise the collected weight W_R within
            T_nabla) or ``"book"`` (minimise the mission cost C_R of (5-5)).
        seed: Seed of the solver's random choices.
        time_limit: Wall-clock limit in seconds.
        **settings: The solver's settings, e.g. ``pop_size=40, iterations=50`` for
            ``de`` or ``num_workers=1`` for ``milp-cpsat``.

    Returns:
        The result, a :class:`~armpa_opt.core.result.SolveResult` whose ``solution`` is
        the route (node ids from S to D) and whose ``objective`` is W_R (or C_R).

    Raises:
        UnknownNameError: If no solver is registered as ``solver``.
        ConfigError: For an unknown setting (the message names it), an objective the
            solver does not support, or an out-of-range value.
        SolverUnavailableError: If the solver's backend is not installed.

    Examples:
        >>> from armpa_opt import generate_network, solve_mission
        >>> net = generate_network(12, seed=3, budget=5000, n_tasks=8)
        >>> exact = solve_mission(net, "milp-cpsat")
        >>> exact.status.value, exact.solution[0] == net.start, exact.solution[-1] == net.end
        ('optimal', True, True)
        >>> de = solve_mission(net, "de", seed=1, pop_size=10, iterations=20)
        >>> de.status.has_solution and de.objective <= exact.objective + 1e-9
        True
        >>> solve_mission(net, "de", popsize=10)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
            ...
        armpa_opt.core.errors.ConfigError: popsize: not a setting of solver 'de'; ...
    """
    from armpa_opt.mission.solvers import REGISTRY
    from armpa_opt.mission.solvers.base import MissionSolver

    instance = _solver_instance(REGISTRY, MissionSolver, solver, settings)
    return instance.solve(_mission_problem(network, objective), seed=seed, time_limit=time_limit)


def _solver_instance(registry: Any, base: type, solver: Any, settings: dict[str, Any]) -> Any:
    """The solver ``solver`` names (built with ``settings``), or ``solver`` itself.

    Raises:
        ConfigError: If settings come with a ready solver (its settings are fixed).
    """
    if isinstance(solver, str):
        cls = registry.get(solver)
        instance = cls(**settings)
        cls.check_available()
        return instance
    if settings:
        raise ConfigError(sorted(settings)[0], "give settings with a solver name, not with "
                          f"a ready solver ({type(solver).__name__} has its own)")
    if not isinstance(solver, base):
        raise ConfigError("solver", f"expected a registry name or a {base.__name__}, "
                          f"got {type(solver).__name__}")
    type(solver).check_available()
    return solver


def solve_leg(
    problem_or_start: LegProblem | PreparedLeg | Any,
    goal: Any = None,
    *,
    solver: str | MotionSolver = "de",
    seed: int | None = None,
    time_limit: float | None = None,
    world: World | None = None,
    current: CurrentField | None = None,
    grid: GridMap | None = None,
    vehicle: Vehicle | None = None,
    obstacles: ObstacleSet | None = None,
    kinematics: str = "crab",
    t0: float = 0.0,
    **settings: Any,
) -> SolveResult:
    """Plan one leg (a B-spline path from start to goal) with a registered motion solver.

    Give either a ready :class:`~armpa_opt.motion.LegProblem` (or a :class:`PreparedLeg`
    from :func:`prepare_leg`), or a start and a goal ``(x, y, z)`` in metres (x east,
    y north, z depth) and the field to cross.

    Args:
        problem_or_start: A leg problem or prepared leg, or the start point.
        goal: The goal point (only with a start point).
        solver: Registry name: ``de``, ``pso``, ``bbo``, ``nlp-ipopt``, ``hybrid``,
            ``scipy-de``, ``pymoo-de``, ``pymoo-pso`` (``armpa motion solvers``), or a
            solver instance already configured (then no ``settings``).
        seed: Seed of the solver's random choices.
        time_limit: Wall-clock limit in seconds.
        world: Take the map, current and vehicle from this world (see :func:`load_world`)
            unless given separately.
        current: Ocean current (default: still water, or the world's).
        grid: Map (default: open water, or the world's); a leg window is cut from it.
        vehicle: Vehicle limits (default: REMUS-100, or the world's).
        obstacles: Obstacles the planner knows (default: none).
        kinematics: ``"crab"`` (heading into the current) or ``"book"``.
        t0: Time the leg starts, seconds (a time-varying current is read from then).
        **settings: The solver's settings, e.g. ``pop_size=40, iterations=50`` for ``de``
            or ``n_starts=2, max_iter=100`` for ``nlp-ipopt``.

    Returns:
        The result, a :class:`~armpa_opt.core.result.SolveResult` whose ``solution`` is a
        :class:`~armpa_opt.motion.PlannedPath` and whose metrics include ``path_time`` (s),
        ``length`` (m) and ``feasible``.

    Raises:
        UnknownNameError: If no solver is registered as ``solver``.
        ConfigError: For an unknown setting (the message names it) or a bad value.
        InputError: For a start or goal on land, outside the map or the depth range.

    Examples:
        >>> from armpa_opt import solve_leg
        >>> from armpa_opt.world import UniformCurrent
        >>> res = solve_leg((0, 0, 10), (2000, 0, 10), current=UniformCurrent(0.5, 0.0),
        ...                 seed=0, pop_size=10, iterations=10)
        >>> res.status.value, round(res.metrics["length"])
        ('feasible', 2000)
        >>> round(res.metrics["path_time"], 1)  # 2000 m at 2.5 + 0.5 m/s over ground
        666.7
    """
    from armpa_opt.motion.solvers import REGISTRY
    from armpa_opt.motion.solvers.base import MotionSolver

    instance = _solver_instance(REGISTRY, MotionSolver, solver, settings)
    problem = _leg_problem(problem_or_start, goal, world, kinematics=kinematics, t0=t0,
                           current=current, grid=grid, vehicle=vehicle, obstacles=obstacles)
    return instance.solve(problem, seed=seed, time_limit=time_limit)


def _leg_problem(problem_or_start: LegProblem | PreparedLeg | Any, goal: Any,
                 world: World | None, *, kinematics: str, t0: float, **field: Any
                 ) -> LegProblem:
    """The leg problem of :func:`solve_leg`'s arguments (a given one, or one built).

    ``field``: the ``current``, ``grid``, ``vehicle`` and ``obstacles`` given (or None).
    """
    from armpa_opt.motion.problem import LegProblem, make_leg_problem

    if isinstance(problem_or_start, PreparedLeg):
        problem_or_start = problem_or_start.problem
    if isinstance(problem_or_start, LegProblem):
        given = {"goal": goal, "world": world, **field}
        extra = [k for k, v in given.items() if v is not None]
        if extra:
            raise InputError(
                f"solve_leg: {', '.join(extra)} cannot be combined with a LegProblem "
                "(the problem already fixes them)"
            )
        return problem_or_start
    if goal is None:
        raise InputError("solve_leg: give a goal (x, y, z) with the start, or a LegProblem")
    if world is not None:
        for key in ("grid", "current", "vehicle"):
            if field[key] is None:
                field[key] = getattr(world, key)
    return make_leg_problem(problem_or_start, goal, t0=t0, kinematics=kinematics, **field)


COORDINATE_LIMIT = 1e7
"""Largest |x| or |y| of a leg end, metres: a quarter of the Earth's circumference."""


@dataclass(frozen=True)
class PreparedLeg:
    """A leg ready to plan: its problem, the map to draw it on, and a label of its inputs.

    Attributes:
        problem: The :class:`~armpa_opt.motion.LegProblem` (:func:`solve_leg` takes it, or
            this prepared leg).
        grid: The whole map the leg lies in (with a dataset current's land merged in), or
            None for open water; for figures.
        instance: A label of what the leg was built from, e.g.
            ``scenario:ch6-s1,seed=0`` or ``leg:0,0,30->900,0,30,current=none,map=none``.
    """

    problem: LegProblem
    grid: GridMap | None
    instance: str

    def plot(self, result: SolveResult, path: str | Path, *, three_d: bool = False) -> None:
        """Draw ``result``'s path over the map, current and obstacles (PNG) to ``path``."""
        from armpa_opt.motion.plot import save_leg_figure

        save_leg_figure(self.problem, {result.solver: result}, path, three_d=three_d,
                        grid=self.grid)


def prepare_leg(
    start: str | Sequence[float] | None = None,
    goal: str | Sequence[float] | None = None,
    *,
    scenario: str | None = None,
    scenario_seed: int = 0,
    current: str | CurrentConfig | Mapping[str, Any] | None = None,
    map_: str | Path | GridMap | None = "default",
    vehicle: str | Vehicle = "remus-100",
    speed: float | None = None,
    vehicle_settings: Mapping[str, Any] | None = None,
    kinematics: str = "crab",
    names: Mapping[str, str] | None = None,
    current_sampling: str = "table",
) -> PreparedLeg:
    """One leg as ``armpa motion solve`` builds it: a book scenario, or a start and a goal.

    A start and a goal are checked against the map, and the leg's window cut from it,
    before the current is read: a dataset current is read for that window only (in
    the Whitsunday frame on the default map, else in the data's own), must cover
    the leg, and its land becomes land of the window. No current may exceed
    :data:`~armpa_opt.world.world.MAX_CURRENT_SPEED` over the window. A scenario
    brings its own map and current (``current`` and ``map_`` are not used).

    Args:
        start: Leg start ``(x, y, z)`` in metres, or the text ``"x,y,z"``.
        goal: Leg goal, likewise.
        scenario: A book scenario of section 6.4 (``ch6-s1``, ``ch6-s2``) instead of a
            start and a goal.
        scenario_seed: Seed of the scenario's instance.
        current: The ocean current: a text as ``--current`` takes it (``none``,
            ``uniform:u=0.3``, ``vortices:count=3``, ``FILE.nc``, ...; a vortex field
            without ``seed=`` has seed 0), a :class:`~armpa_opt.world.config.CurrentConfig`
            or a dict of its keys (default: still water).
        map_: ``"default"`` (the Whitsunday map), ``"none"`` or None (open water), a map
            file (``.npz``, or an image clustered as :func:`cluster_map_image` does) or a
            :class:`~armpa_opt.world.GridMap`.
        vehicle: ``"remus-100"`` (the book's limits, or the scenario's vehicle),
            ``"none"`` (a point vehicle without surge, sway and yaw-rate limits) or a
            :class:`~armpa_opt.world.Vehicle`.
        speed: Water-referenced speed in m/s (default: the vehicle's).
        vehicle_settings: Further :class:`~armpa_opt.world.Vehicle` fields
            (``{"sway_max": 0.8}``).
        kinematics: ``"crab"`` (heading into the current) or ``"book"``.
        names: What errors call the arguments (default: their names; ``map_`` is
            ``map``), e.g. the CLI's ``{"start": "--start", "map": "--map", ...}``.
        current_sampling: How the planner's compiled cost reads a vortex current:
            ``"table"`` (default, a bicubic table whose measured error is below 1e-4 of
            the vehicle speed) or ``"exact"`` (the analytic field; see
            :class:`~armpa_opt.motion.problem.LegProblem`).

    Returns:
        The :class:`PreparedLeg`; :func:`solve_leg` plans it.

    Raises:
        ConfigError: For a malformed point, an unknown scenario, kinematics or vehicle, a
            bad speed, vehicle setting or current, or a current too fast over the window.
        InputError: For both a scenario and a start/goal, or neither; a start or goal on
            land, outside the map or the depth range; a missing or unreadable map or
            dataset.

    Examples:
        >>> from armpa_opt import prepare_leg, solve_leg
        >>> leg = prepare_leg("0,0,30", (900, 0, 30), map_="none", current="uniform:u=0.3")
        >>> leg.instance, leg.problem.bounds == prepare_leg((0, 0, 30), "900,0,30",
        ...                                                 map_=None).problem.bounds
        ('leg:0,0,30->900,0,30,current=uniform:u=0.3,map=none', True)
        >>> solve_leg(leg, seed=0, pop_size=8, iterations=3).status.value
        'feasible'
        >>> prepare_leg("0,0", (900, 0, 30))
        Traceback (most recent call last):
            ...
        armpa_opt.core.errors.ConfigError: start: expected three finite numbers x,y,z, got '0,0'
    """
    from armpa_opt.core.rng import check_seed
    from armpa_opt.motion.problem import CURRENT_SAMPLING, make_leg_problem
    from armpa_opt.world import REMUS_100

    n = _namer(names)
    if kinematics not in ("crab", "book"):
        raise ConfigError(n("kinematics"), f"must be crab or book, got {kinematics!r}")
    if current_sampling not in CURRENT_SAMPLING:
        raise ConfigError(n("current_sampling"), f"must be one of {', '.join(CURRENT_SAMPLING)}, "
                          f"got {current_sampling!r}")
    if vehicle_settings is not None and not isinstance(vehicle_settings, Mapping):
        raise ConfigError(n("vehicle_settings"), "must be a mapping of vehicle fields, got "
                          f"{type(vehicle_settings).__name__}")
    if scenario is not None:
        from armpa_opt.motion.scenarios import build_scenario

        if start is not None or goal is not None:
            raise InputError(f"give either {n('scenario')} or {n('start')}/{n('goal')}, "
                             "not both")
        sc = build_scenario(scenario, check_seed(scenario_seed, n("scenario_seed")))
        veh = _leg_vehicle(sc.world.vehicle, vehicle, speed, vehicle_settings, n)
        return PreparedLeg(sc.problem(kinematics=kinematics, vehicle=veh,
                                      current_sampling=current_sampling), sc.world.grid,
                           f"scenario:{scenario},seed={scenario_seed}")
    if start is None or goal is None:
        raise InputError(f"give {n('start')} and {n('goal')} (x,y,z in m), or {n('scenario')}")
    a, b = _leg_point(start, n("start")), _leg_point(goal, n("goal"))
    grid = _leg_map(map_, n("map"))
    extent = grid.extent if grid is not None else (
        min(a[0], b[0]) - 2000, max(a[0], b[0]) + 2000,
        min(a[1], b[1]) - 2000, max(a[1], b[1]) + 2000)
    veh = _leg_vehicle(REMUS_100, vehicle, speed, vehicle_settings, n)
    # the leg's ends checked against the map, and its window, before any current is read
    bounds = make_leg_problem(a, b, grid=grid, vehicle=veh, kinematics=kinematics).bounds
    field = _leg_current(current, a, b, bounds, anchored=isinstance(map_, str)
                         and map_ == "default", vortex_extent=extent, option=n("current"))
    problem = make_leg_problem(a, b, grid=grid, current=field, vehicle=veh,
                               kinematics=kinematics, current_sampling=current_sampling)
    if grid is not None and field.has_land:
        grid = field.merge_land(grid)  # the figure shows the current's land as the planner did
    return PreparedLeg(problem, grid, f"leg:{_label(start)}->{_label(goal)},current="
                       f"{_label(current)},map={_label(map_)}")


def _label(value: Any) -> str:
    """A leg input as the instance label shows it: a text as written, else compactly."""
    from armpa_opt.world.grid import GridMap

    if isinstance(value, str | Path):
        return str(value)
    if value is None:
        return "none"
    if isinstance(value, GridMap):
        return "grid"
    if isinstance(value, Mapping) or hasattr(value, "model_dump"):
        table = dict(value) if isinstance(value, Mapping) else value.model_dump(
            exclude_unset=True)
        kind = table.pop("kind", "vortices")
        return f"{kind}:" + ",".join(f"{k}={v}" for k, v in table.items()) if table else kind
    return ",".join(f"{float(v):g}" for v in value)


def _leg_point(value: str | Sequence[float], name: str) -> Any:
    """``"x,y,z"`` or ``(x, y, z)`` → array, with a clear error naming ``name``."""
    import numpy as np

    try:
        vals = [float(v) for v in (value.split(",") if isinstance(value, str) else value)]
    except (TypeError, ValueError):
        raise ConfigError(name, f"expected x,y,z in metres, got {value!r}") from None
    if len(vals) != 3 or not np.all(np.isfinite(vals)):
        raise ConfigError(name, f"expected three finite numbers x,y,z, got {value!r}")
    if max(abs(vals[0]), abs(vals[1])) > COORDINATE_LIMIT:
        # past this a local east/north frame means nothing, and lengths overflow
        raise ConfigError(name, f"x and y must be within ±{COORDINATE_LIMIT:g} m of the "
                          f"map's origin, got {value!r}")
    return np.array(vals)


def _leg_map(spec: str | Path | GridMap | None, option: str) -> GridMap | None:
    """The map of a leg: ``default`` (Whitsunday), ``none``, a map file or a GridMap."""
    from armpa_opt.world import GridMap, map_from_image, whitsunday_map

    if spec is None or isinstance(spec, GridMap):
        return spec
    if spec == "none":
        return None
    if spec == "default":
        return whitsunday_map()
    p = Path(spec)
    if not p.exists():
        raise InputError(f"{option} {spec}: file does not exist (or give 'default' or 'none')")
    if not p.is_file():
        raise InputError(f"{option} {spec}: is a folder; give a map file")
    if p.suffix == ".npz":
        return GridMap.load(p)
    return map_from_image(p)


def _leg_current(current: str | CurrentConfig | Mapping[str, Any] | None, a: Any, b: Any,
                 bounds: tuple, *, anchored: bool, vortex_extent: tuple, option: str
                 ) -> CurrentField:
    """The current of a leg, read for (and its speed checked over) the window ``bounds``.

    An analytic field is built over ``vortex_extent`` (a vortex field's seed is 0 unless
    given); a dataset is read for ``bounds`` in the Whitsunday frame when ``anchored``,
    else in the data's own.
    """
    from armpa_opt.core.config import validate
    from armpa_opt.world.config import CurrentConfig
    from armpa_opt.world.current_text import current_config
    from armpa_opt.world.world import (
        build_current,
        check_current_speed,
        open_dataset_current,
        whitsunday_window,
    )

    if current is None or isinstance(current, str):
        cc = current_config("none" if current is None else current, option, vortex_seed=0)
    else:
        cc = current if isinstance(current, CurrentConfig) else validate(
            CurrentConfig, dict(current), option)
    depths = (float(min(a[2], b[2])), float(max(a[2], b[2])))
    if cc.kind == "netcdf":
        field = open_dataset_current(cc.path, cc, frame=whitsunday_window() if anchored else None,
                                     bounds=bounds, depths=depths, settings=option)
    else:
        field = build_current(cc, extent=vortex_extent, seed=0 if cc.seed is None else cc.seed)
    check_current_speed(field, bounds, depths, kind=cc.kind, field=option,
                        what="the leg window")
    return field


def _leg_vehicle(base: Vehicle, kind: str | Vehicle, speed: float | None,
                 settings: Mapping[str, Any] | None, n: Callable[[str], str]) -> Vehicle:
    """The vehicle of a leg: a base model (or ``kind`` itself), ``speed`` and settings."""
    import math

    from armpa_opt.core.config import validate
    from armpa_opt.world import Vehicle

    if speed is not None and not (math.isfinite(speed) and speed > 0):
        raise ConfigError(n("speed"), f"must be a finite speed > 0 m/s, got {speed}")
    if isinstance(kind, Vehicle):
        base = kind
    elif kind == "none":
        base = Vehicle.point(base.speed, base.depth_min, base.depth_max)
    elif kind != "remus-100":
        raise ConfigError(n("vehicle"), f"must be remus-100, none or a Vehicle, got {kind!r}")
    values = base.model_dump()
    if speed is not None:
        values["speed"] = speed
        if "u_max" not in (settings or {}) and math.isfinite(values["u_max"]):
            values["u_max"] = max(values["u_max"], speed)
    values.update(settings or {})
    return validate(Vehicle, values, "vehicle")


def load_world(
    path: str | Path | Mapping[str, Any] | None = None, *, seed: int | None = None,
    current: Any = None,
) -> World:
    """The operating field: map, ocean current, obstacle model, vehicle and sonar.

    Args:
        path: A world TOML file (keys at top level or under ``[world]``, e.g. the
            book's formulations) or a built-in formulation's name, a dict of the same
            keys, or ``None`` for the default world (the Whitsunday map, a vortex
            current, REMUS-100).
        seed: Root seed of the random parts (overrides the file's ``seed``).
        current: Replaces the world's current: a
            :class:`~armpa_opt.world.config.CurrentConfig` or a dict of its keys
            (``{"kind": "uniform", "u": 0.3}``).

    Returns:
        The world, a :class:`~armpa_opt.world.World`.

    Raises:
        InputError: If the file does not exist or is not valid TOML.
        ConfigError: For an unknown key or an out-of-range value.

    Examples:
        >>> from armpa_opt import load_world
        >>> world = load_world(seed=2)
        >>> world.grid.extent, world.vehicle.speed
        ((0.0, 10000.0, 0.0, 10000.0), 2.5)
        >>> lake = load_world({"map": {"source": "none", "width_km": 2, "height_km": 2},
        ...                    "current": {"kind": "uniform", "u": 0.3}})
        >>> lake.grid.extent, lake.grid.land_fraction
        ((0.0, 2000.0, 0.0, 2000.0), 0.0)
    """
    from armpa_opt.core.config import validate
    from armpa_opt.core.resources import formulation_path
    from armpa_opt.core.rng import check_seed
    from armpa_opt.world import world as _world
    from armpa_opt.world.config import CurrentConfig, WorldConfig

    base_dir = None
    if path is None:
        cfg = WorldConfig()
    elif isinstance(path, Mapping):
        cfg = validate(WorldConfig, dict(path))
    else:
        file = formulation_path(path, "world config")
        cfg, base_dir = _world.read_world_config(file), file.parent
    update: dict[str, Any] = {}
    if seed is not None:
        update["seed"] = check_seed(seed)
    if current is not None:
        update["current"] = (current if isinstance(current, CurrentConfig)
                             else validate(CurrentConfig, current, "current"))
    return _world.build_world(cfg.model_copy(update=update) if update else cfg,
                              base_dir=base_dir)


def extract_map(
    west: float = 148.86,
    south: float = -20.32,
    *,
    width_km: float = 10.0,
    height_km: float = 10.0,
    resolution: float = 10.0,
    shallow_band: float = 40.0,
) -> GridMap:
    """Rasterise the GSHHG coastline of a lon/lat window into a map (needs the maps extra).

    The default window is the book's Whitsunday map. Cells are water (0), the shallow,
    uncertain band along the coast (0.5) and land (1).

    Args:
        west: The window's west edge, °E (from -180 to below 180).
        south: The window's south edge, °N.
        width_km: The window's east-west extent in km (> 0).
        height_km: Its north-south extent in km (> 0).
        resolution: Side of a cell in metres (> 0).
        shallow_band: How far from land the shallow band reaches, metres (>= 0).

    Returns:
        The map, a :class:`~armpa_opt.world.GridMap` (its ``save`` writes an ``.npz``).

    Raises:
        ConfigError: Naming the argument: a window that is empty or outside the valid
            longitudes and latitudes, or a resolution or band out of range.
        MapDataUnavailableError: If the ``maps`` extra is not installed.
    """
    from armpa_opt.world.coastline import extract_gshhg

    return extract_gshhg(west, south, width_km, height_km, resolution, shallow_band)


def cluster_map_image(image: str | Path, *, resolution: float = 10.0, seed: int = 0
                      ) -> GridMap:
    """A map from a colour image: k-means clusters its pixels into coast, uncertain, water.

    One pixel becomes one cell (book 6.1.1); the darkest-blue cluster is water, the
    one between is the uncertain band (0.5), the rest coast (1).

    Args:
        image: A PNG or JPEG file (anything Pillow reads).
        resolution: Metres per pixel.
        seed: Seed of the clustering.

    Returns:
        The map, a :class:`~armpa_opt.world.GridMap` (its ``save`` writes an ``.npz``).

    Raises:
        InputError: If the file is missing, a folder or not a readable image.
        ConfigError: If ``resolution`` is not a number > 0 or ``seed`` not in [0, 2^32).
    """
    from armpa_opt.core.rng import check_seed
    from armpa_opt.world.imagemap import map_from_image

    return map_from_image(image, resolution=resolution, seed=check_seed(seed))


EXPORT_FORMATS = ("netcdf",)
"""Formats :func:`export_current` writes."""

MAX_EXPORT_NODES = 50_000_000
"""Largest number of grid nodes (x · y · depth · time) :func:`export_current` writes."""

MAX_EXPORT_TIMES = 100_000
"""Largest number of times :func:`export_current` writes."""


@dataclass(frozen=True)
class CurrentExport:
    """The grid :func:`export_current` wrote.

    Attributes:
        coordinates: ``"lon/lat"`` or ``"x/y metres"``.
        depths: Its depths, metres.
        times: Its times, seconds of mission time.
        nodes: Its size, x · y · depth · time.
    """

    coordinates: str
    depths: tuple[float, ...]
    times: tuple[float, ...]
    nodes: int


def export_current(
    world: World,
    path: str | Path,
    *,
    format: str = "netcdf",
    spacing: float = 100.0,
    depths: str | Sequence[float] | None = None,
    times: str | Sequence[float] | None = None,
    horizon: float | None = None,
    step: float | None = None,
    lonlat: bool | None = None,
    names: Mapping[str, str] | None = None,
) -> CurrentExport:
    """Write a world's current on a regular grid over its map as a CF NetCDF file (SPEC 6.2).

    The file reads back as a ``netcdf`` current (``--current FILE.nc``).

    Args:
        world: The world (see :func:`load_world`).
        path: The file to write (its folder must exist).
        format: The file format, one of :data:`EXPORT_FORMATS` (only ``"netcdf"`` for now).
        spacing: Horizontal grid spacing, metres, in [1, 100000].
        depths: Strictly increasing depths in [0, 11000] m, or their text ``"0,50,100"``
            (default: a vortex field's layers, else the vehicle's depth range).
        times: Strictly increasing times in [0, 1e9] s, or their text (not with
            ``horizon``/``step``).
        horizon: The last time, s: times are ``0, step, ..., horizon`` (default: a vortex
            field's horizon, else 0).
        step: The time step, s (default: a vortex field's update period).
        lonlat: Coordinates in lon/lat (needs a map with a geographic anchor: the
            Whitsunday map) or, False, x/y metres (default: lon/lat where the map has one).
        names: What errors call the arguments (default: their names).

    Returns:
        A :class:`CurrentExport`: the grid's coordinates, depths, times and size.

    Raises:
        ConfigError: Naming the argument of a value out of range, or a grid of more than
            :data:`MAX_EXPORT_NODES` nodes.
        InputError: For both ``times`` and ``horizon``/``step``.
    """
    import math

    from armpa_opt.world import VortexCurrent
    from armpa_opt.world.gridded import export_netcdf
    from armpa_opt.world.world import map_frame

    n = _namer(names, metres="lonlat=False")
    if format.lower() not in EXPORT_FORMATS:
        raise ConfigError(n("format"), f"must be one of {', '.join(EXPORT_FORMATS)} (the only "
                          f"format written for now), got {format!r}")
    if not (math.isfinite(spacing) and 1.0 <= spacing <= 100_000.0):
        raise ConfigError(n("spacing"), f"must be a number of metres in [1, 100000], "
                          f"got {spacing}")
    frame = map_frame(world.config.map)
    if lonlat and frame is None:
        raise ConfigError(n("lonlat"), f"the {world.config.map.source} map has no geographic "
                          f"anchor (only the Whitsunday map has one); use {n('metres')}")
    if lonlat is False:
        frame = None
    field = world.current
    if depths is not None:
        zs = _increasing(depths, n("depths"), 0.0, 11_000.0)
    elif isinstance(field, VortexCurrent):
        zs = tuple(float(z) for z in field.depths)
    else:
        zs = (world.vehicle.depth_min, world.vehicle.depth_max)
    ts = _export_times(field, times, horizon, step, n)
    xmin, xmax, ymin, ymax = world.grid.extent
    nodes = (math.floor((xmax - xmin) / spacing) + 1) * (math.floor((ymax - ymin) / spacing)
                                                         + 1) * len(zs) * len(ts)
    if nodes > MAX_EXPORT_NODES:
        raise ConfigError(n("spacing"), f"the grid would have {nodes:,} nodes (x · y · depth · "
                          f"time); at most {MAX_EXPORT_NODES:,}: widen {n('spacing')} or "
                          f"{n('step')}")
    export_netcdf(field, Path(path), bounds=world.grid.extent, spacing=spacing, depths=zs,
                  times=ts, frame=frame)
    return CurrentExport("lon/lat" if frame is not None else "x/y metres", zs, ts, nodes)


def _increasing(values: str | Sequence[float], name: str, lo: float, hi: float
                ) -> tuple[float, ...]:
    """Strictly increasing finite numbers in ``[lo, hi]``: ``values``, or their text."""
    import numpy as np

    try:
        out = tuple(float(v) for v in (values.split(",") if isinstance(values, str)
                                       else values))
    except (TypeError, ValueError):
        raise ConfigError(name, f"expected comma-separated numbers, got {values!r}") from None
    arr = np.array(out)
    if not (arr.size and np.all(np.isfinite(arr)) and np.all((lo <= arr) & (arr <= hi))):
        raise ConfigError(name, f"every value must be a finite number in [{lo:g}, {hi:g}], "
                          f"got {values!r}")
    if np.any(np.diff(arr) <= 0):
        raise ConfigError(name, f"values must be strictly increasing, got {values!r}")
    return out


def _export_times(field: CurrentField, times: str | Sequence[float] | None,
                  horizon: float | None, step: float | None, n: Callable[[str], str]
                  ) -> tuple[float, ...]:
    """The export's times: ``times``, or ``0, step, …, horizon`` (default: the field's)."""
    import math

    from armpa_opt.world import VortexCurrent

    if times is not None:
        if horizon is not None or step is not None:
            raise InputError(f"give either {n('times')} or {n('horizon')}/{n('step')}, "
                             "not both")
        return _increasing(times, n("times"), 0.0, 1e9)
    vortex = isinstance(field, VortexCurrent)
    if horizon is None:
        horizon = field.horizon if vortex else 0.0
    if step is None:
        step = field.update_period if vortex else max(horizon, 1.0)
    if not (math.isfinite(horizon) and 0 <= horizon <= 1e9):
        raise ConfigError(n("horizon"), f"must be a number of seconds in [0, 1e9], "
                          f"got {horizon}")
    if not (math.isfinite(step) and step > 0):
        raise ConfigError(n("step"), f"must be a number of seconds > 0, got {step}")
    count = math.floor(horizon / step + 1e-9) + 1
    if count > MAX_EXPORT_TIMES:
        raise ConfigError(n("step"), f"{n('horizon')} / {n('step')} makes {count:,} times; at "
                          f"most {MAX_EXPORT_TIMES:,}")
    return tuple(k * step for k in range(count))


def load_config(config: ArmpaConfig | Mapping[str, Any] | str | Path | None = None
                ) -> ArmpaConfig:
    """An ARMPA configuration, validated (``None``: the book's chapter-7 mission).

    Args:
        config: A built-in formulation's name (``armpa_ch7``, ``armpa_quick``), a TOML
            file, a dict of the same tables (``world``, ``network``, ``loop``,
            ``solvers``) or an :class:`~armpa_opt.synchron.ArmpaConfig`.

    Raises:
        ConfigError: For an unknown key, setting or out-of-range value.
        InputError: If the file does not exist or is not valid TOML.
    """
    from pydantic import ValidationError

    from armpa_opt.core.config import validation_to_config_error
    from armpa_opt.core.resources import formulation_path
    from armpa_opt.synchron.config import ArmpaConfig, read_config

    if config is None or isinstance(config, ArmpaConfig):
        return config or ArmpaConfig()
    if isinstance(config, Mapping):
        try:
            return ArmpaConfig.model_validate(dict(config))
        except ValidationError as exc:
            raise validation_to_config_error(exc, ArmpaConfig, "") from None
    return read_config(formulation_path(config, "config"))


@dataclass(frozen=True)
class PreparedMission:
    """A mission ready to fly: its world, network and Synchron loop, and the root seed.

    Attributes:
        config: The configuration it was built from.
        world: The operating field (map, current, obstacles, vehicle).
        network: The operation network the mission planner routes through.
        harness: The Synchron loop, with both planners.
        seed: Root seed of the world, network and run.
    """

    config: ArmpaConfig
    world: World
    network: OperationNetwork
    harness: Synchron
    seed: int

    def run(self, on_event: Callable[[Event], None] | None = None) -> MissionResult:
        """Fly the mission once (``on_event``: called with each timeline event)."""
        return self.harness.run(seed=self.seed, on_event=on_event)

    def plot(self, result: MissionResult, path: str | Path, *, three_d: bool = False) -> None:
        """Draw the Fig 7.8 picture of ``result`` (map, plans, flown paths) to ``path``."""
        from armpa_opt.synchron.report import plot_mission

        Path(path).parent.mkdir(parents=True, exist_ok=True)
        plot_mission(result, self.world, self.network, path, three_d=three_d)


def prepare_mission(
    config: ArmpaConfig | Mapping[str, Any] | str | Path | None = None,
    *,
    mission_solver: str | None = None,
    motion_solver: str | None = None,
    seed: int | None = None,
    concurrent: bool | None = None,
    base_dir: str | Path | None = None,
) -> PreparedMission:
    """Build one ARMPA mission: the world, the network and the loop, all from one seed.

    Args:
        config: As for :func:`run_mission`.
        mission_solver: Mission solver name (default: the config's).
        motion_solver: Motion solver name (default: the config's).
        seed: Root seed of the world, network and run (default: the config's).
        concurrent: Plan the next leg while flying the current one (default: config).
        base_dir: Folder the config's relative file names (a map image, a NetCDF
            current) are read from (default: the config file's folder, else the
            working folder).

    Returns:
        The :class:`PreparedMission`; its ``run()`` flies it.

    Raises:
        ConfigError: For an unknown key, setting or out-of-range value.
        InputError: If the config file does not exist or is not valid TOML.
    """
    from armpa_opt.core.resources import formulation_path
    from armpa_opt.synchron.config import build_mission

    if base_dir is None and isinstance(config, str | Path):
        base_dir = formulation_path(config, "config").parent
    cfg = load_config(config)
    if concurrent is not None:
        cfg = cfg.model_copy(
            update={"loop": cfg.loop.model_copy(update={"concurrent": concurrent})}
        )
    root = cfg.seed if seed is None else seed
    world, network, harness = build_mission(
        cfg, seed=root, mission_solver=mission_solver, motion_solver=motion_solver,
        base_dir=None if base_dir is None else Path(base_dir),
    )
    return PreparedMission(cfg, world, network, harness, root)


def run_mission(
    config: ArmpaConfig | Mapping[str, Any] | str | Path | None = None,
    *,
    figure: str | Path | None = None,
    on_event: Callable[[Event], None] | None = None,
    **options: Any,
) -> MissionResult:
    """Run one closed-loop ARMPA mission in simulation (book chapter 7).

    The mission planner routes through the operation network, the motion planner
    flies each leg through the current and the sensed obstacles, and the Synchron
    loop re-plans when legs run late or obstacles appear. The mission is built by
    :func:`prepare_mission`, flown once, and drawn if asked.

    Args:
        config: An ARMPA TOML file or a built-in formulation's name (``armpa_ch7``,
            ``armpa_quick``), a dict of the same tables (``world``, ``network``,
            ``loop``, ``solvers``), an :class:`~armpa_opt.synchron.ArmpaConfig`, or
            ``None`` for chapter 7.
        figure: Also draw the Fig 7.8 picture (map, plans, flown paths) to this file.
        on_event: Called with each timeline event as it happens.
        **options: :func:`prepare_mission`'s ``mission_solver``, ``motion_solver``,
            ``seed``, ``concurrent`` and ``base_dir`` (default: the config's).

    Returns:
        The mission's :class:`~armpa_opt.synchron.MissionResult` (plans, legs, events,
        ``success``, route time, weight, CPU times).

    Raises:
        ConfigError: For an unknown key, setting or out-of-range value.
        InputError: If the config file does not exist or is not valid TOML.

    Examples:
        >>> from armpa_opt import run_mission
        >>> small = {
        ...     "network": {"nodes_min": 8, "nodes_max": 8, "n_tasks": 4, "budget": 9000},
        ...     "solvers": {"mission_options": {"pop_size": 10, "iterations": 10},
        ...                 "motion_options": {"pop_size": 10, "iterations": 10}},
        ...     "loop": {"replan_iterations": 5},
        ... }
        >>> result = run_mission(small, seed=1)
        >>> result.route[0] == result.start, result.route[-1] == result.end
        (True, True)
        >>> len(result.legs) == len(result.route) - 1
        True
    """
    mission = prepare_mission(config, **options)
    result = mission.run(on_event)
    if figure is not None:
        mission.plot(result, figure)
    return result
