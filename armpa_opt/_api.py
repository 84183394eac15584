"""The top-level functions of :mod:`armpa_opt`: thin wrappers over the layers' registries.

``generate_network`` and ``solve_mission`` for the mission layer, ``solve_leg``
for the motion layer, ``load_world`` for the operating field and
``run_mission`` for the closed ARMPA loop. Solver settings are keyword
arguments validated by the solver's own configuration, so a misspelt setting
is a :class:`~armpa_opt.core.errors.ConfigError` that names it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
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
    from armpa_opt.world.current import CurrentField
    from armpa_opt.world.grid import GridMap
    from armpa_opt.world.obstacles import ObstacleSet
    from armpa_opt.world.vehicle import Vehicle
    from armpa_opt.world.world import World

__all__ = ["PreparedMission", "generate_network", "load_config", "load_network", "load_world",
           "prepare_mission", "run_mission", "solve_leg", "solve_mission"]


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
    problem_or_start: LegProblem | Any,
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

    Give either a ready :class:`~armpa_opt.motion.LegProblem`, or a start and a goal
    ``(x, y, z)`` in metres (x east, y north, z depth) and the field to cross.

    Args:
        problem_or_start: A leg problem, or the start point.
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
    problem = _leg_problem(
        problem_or_start,
        goal,
        world=world,
        current=current,
        grid=grid,
        vehicle=vehicle,
        obstacles=obstacles,
        kinematics=kinematics,
        t0=t0,
    )
    return instance.solve(problem, seed=seed, time_limit=time_limit)


def _leg_problem(
    problem_or_start: LegProblem | Any,
    goal: Any,
    *,
    world: World | None,
    current: CurrentField | None,
    grid: GridMap | None,
    vehicle: Vehicle | None,
    obstacles: ObstacleSet | None,
    kinematics: str,
    t0: float,
) -> LegProblem:
    """The leg problem of :func:`solve_leg`'s arguments (a given one, or one built)."""
    from armpa_opt.motion.problem import LegProblem, make_leg_problem

    if isinstance(problem_or_start, LegProblem):
        given = {
            "goal": goal,
            "world": world,
            "current": current,
            "grid": grid,
            "vehicle": vehicle,
            "obstacles": obstacles,
        }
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
        grid = world.grid if grid is None else grid
        current = world.current if current is None else current
        vehicle = world.vehicle if vehicle is None else vehicle
    return make_leg_problem(
        problem_or_start,
        goal,
        t0=t0,
        grid=grid,
        current=current,
        obstacles=obstacles,
        vehicle=vehicle,
        kinematics=kinematics,
    )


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
    mission_solver: str | None = None,
    motion_solver: str | None = None,
    seed: int | None = None,
    concurrent: bool | None = None,
    figure: str | Path | None = None,
    on_event: Callable[[Event], None] | None = None,
) -> MissionResult:
    """Run one closed-loop ARMPA mission in simulation (book chapter 7).

    The mission planner routes through the operation network, the motion planner
    flies each leg through the current and the sensed obstacles, and the Synchron
    loop re-plans when legs run late or obstacles appear.

    Args:
        config: An ARMPA TOML file or a built-in formulation's name (``armpa_ch7``,
            ``armpa_quick``), a dict of the same tables (``world``, ``network``,
            ``loop``, ``solvers``), an :class:`~armpa_opt.synchron.ArmpaConfig`, or
            ``None`` for chapter 7.
        mission_solver: Mission solver name (default: the config's).
        motion_solver: Motion solver name (default: the config's).
        seed: Root seed of the world, network and run (default: the config's).
        concurrent: Plan the next leg while flying the current one (default: config).
        figure: Also draw the Fig 7.8 picture (map, plans, flown paths) to this file.
        on_event: Called with each timeline event as it happens.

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
    mission = prepare_mission(config, mission_solver=mission_solver,
                              motion_solver=motion_solver, seed=seed, concurrent=concurrent)
    result = mission.run(on_event)
    if figure is not None:
        mission.plot(result, figure)
    return result
