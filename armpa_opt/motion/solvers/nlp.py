"""CasADi/IPOPT motion planner over the spline control points (SPEC 3.4).

Decision variables are the ``3n`` free control-point coordinates; the sample
points are the constant B-spline design matrix times them (6-9). The
objective is the travel time ``T_℘ = Σ ds_k / v_g,k`` (or the length), with
the ground speed of the chosen kinematics model and the current written
symbolically (:mod:`armpa_opt.motion.solvers.casadi_model`). Constraints:

* crab feasibility ``|υ|² − |c⊥|² ≥ δ`` and ``v_g ≥ v_min`` per segment;
* sway ``|v| ≤ v_max`` and yaw rate ``|Δψ| ≤ ψ̇_max · Δt`` per sample;
* coast clearance ``clr(p_k) ≥ margin`` through an interpolant of the
  distance field;
* obstacle clearance ``‖p_k − o(t_k)‖ ≥ r(t_k) + margin`` at each sample's
  arrival time ``t_k = t0 + Σ_{j<k} ds_j / v_g,j``;
* depth by bounds on the control points (a B-spline lies in the convex hull
  of its control points, so the samples stay in [depth_min, depth_max]);
  surge never exceeds ``|υ| ≤ u_max`` in either model.

IPOPT is local: ``nlp-ipopt`` runs a seeded multistart (straight leg plus
perturbations of it) and ``hybrid`` polishes a DE result. Both build the NLP
and one IPOPT instance once per problem and re-use them for every start; the
time limit reaches IPOPT through an iteration callback that stops it at the
deadline, and if the limit passes while the NLP is still being built the best
start comes back unsolved with status ``TIME_LIMIT``. The segment times are
finite for every point (the crab root and the ground speed are smoothed
maxima), so legs where the current beats the vehicle end feasible or
infeasible rather than in a numerical error. IPOPT's return codes map
onto the common statuses through :data:`STATUS_MAP`; the chosen point is
re-evaluated with the numpy metrics, which decide feasibility.
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
import time
import weakref
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.core.result import Status
from armpa_opt.motion.cost import evaluate
from armpa_opt.motion.metrics import path_metrics
from armpa_opt.motion.problem import LegProblem
from armpa_opt.motion.solvers.base import REGISTRY, MotionSolver, MotionSolverConfig, RunOutcome
from armpa_opt.optim.base import check_choice, check_int, check_range

logger = logging.getLogger(__name__)

STATUS_MAP: dict[str, Status] = {
    "Solve_Succeeded": Status.FEASIBLE,
    "Solved_To_Acceptable_Level": Status.FEASIBLE,
    "Feasible_Point_Found": Status.FEASIBLE,
    "Search_Direction_Becomes_Too_Small": Status.FEASIBLE,
    "Maximum_Iterations_Exceeded": Status.ITERATION_LIMIT,
    "Maximum_CpuTime_Exceeded": Status.TIME_LIMIT,
    "Maximum_WallTime_Exceeded": Status.TIME_LIMIT,
    "Infeasible_Problem_Detected": Status.INFEASIBLE,
    "Restoration_Failed": Status.NUMERICAL_ERROR,
    "Error_In_Step_Computation": Status.NUMERICAL_ERROR,
    "Diverging_Iterates": Status.NUMERICAL_ERROR,
    "Invalid_Number_Detected": Status.NUMERICAL_ERROR,
    "Not_Enough_Degrees_Of_Freedom": Status.ERROR,
    "Invalid_Problem_Definition": Status.ERROR,
    "Invalid_Option": Status.ERROR,
    "User_Requested_Stop": Status.ERROR,
    "Internal_Error": Status.ERROR,
    "Insufficient_Memory": Status.ERROR,
}
"""IPOPT return status → common status. "Success" codes become ``FEASIBLE`` only
if the numpy metrics confirm the path (IPOPT's optimum is local, never proven)."""


@dataclass(frozen=True, kw_only=True)
class NLPConfig(MotionSolverConfig):
    """Settings of the IPOPT planner.

    Attributes:
        n_starts: Multistart size (the straight leg is always the first start).
        start_spread: Std of the start perturbations, fraction of the leg length.
        max_iter: IPOPT iteration limit per start.
        tol: IPOPT convergence tolerance.
        hessian: ``"exact"`` or ``"limited-memory"``.
        coast_interpolant: ``"bspline"`` or ``"linear"``.
        min_speed_fraction: Lower bound on ``v_g`` (and on the crab root) as a
            fraction of ``|υ|``.
        current_mode: ``"piecewise"`` (snapshots blended by arrival time) or
            ``"start"`` (the snapshot in force at the leg's start).
    """

    n_starts: int = 4
    start_spread: float = 0.15
    max_iter: int = 300
    tol: float = 1e-8
    hessian: str = "limited-memory"
    coast_interpolant: str = "linear"
    min_speed_fraction: float = 0.1
    current_mode: str = "piecewise"

    def __post_init__(self) -> None:
        check_int(self, "n_starts", 1)
        check_int(self, "max_iter", 1)
        check_range(self, "start_spread", 0.0, 10.0)
        check_range(self, "tol", 1e-14, 1.0)
        check_range(self, "min_speed_fraction", 1e-3, 1.0)
        check_choice(self, "hessian", ("exact", "limited-memory"))
        check_choice(self, "coast_interpolant", ("bspline", "linear"))
        check_choice(self, "current_mode", ("piecewise", "start"))


DEADLINE_STATUS = "Deadline_Reached"
"""Return code recorded when the iteration callback stopped IPOPT at the solve's time limit."""

STATUS_MAP[DEADLINE_STATUS] = Status.TIME_LIMIT

EXPAND_MAX_NODES = 50_000
"""Graphs whose current evaluations total at most this many nodes are expanded to SX."""


class _OutOfTime(Exception):
    """The time limit passed while the NLP was still being built."""


class _Constraints:
    """The constraint vector ``g`` with its bounds, filled block by block."""

    def __init__(self):
        self.blocks, self.lbg, self.ubg = [], [], []

    def add(self, expr, lo: float, hi: float) -> None:
        n = expr.shape[0]
        self.blocks.append(expr)
        self.lbg.extend([lo] * n)
        self.ubg.extend([hi] * n)


def _samples(problem: LegProblem, X):
    """(6-9) the sample points ``(m, 3)``: the design matrix times the free control points."""
    import casadi as ca

    b = problem.basis
    free = ca.reshape(X, 3, b.n_free).T  # rows: free control points
    M = np.asarray(b.matrix)
    const = np.outer(M[:, 0], problem.start) + np.outer(M[:, -1], problem.goal)
    return ca.mtimes(ca.DM(M[:, 1:-1]), free) + ca.DM(const)


def _speed_terms(problem: LegProblem, vmin: float, c, d, ds):
    """Ground speed, crab discriminant and segment time of segments with current ``c``.

    Finite everywhere: the crab root is taken of a smoothed ``max(disc, 0)`` and the
    time of a smoothed ``max(v_g, vmin/2)``, so points where the current beats the
    vehicle give large but finite times (the constraints ``disc ≥ vmin²`` and
    ``v_g ≥ vmin`` keep the solution where the smoothing adds at most 5e-5 relative,
    at the bounds themselves, and ~3e-7 at ``v_g ≈ |υ|``).
    """
    from armpa_opt.motion.solvers.casadi_model import smooth_max

    V = problem.speed
    along = (c[0] * d[0] + c[1] * d[1] + c[2] * d[2]) / ds
    disc = V**2 - (c[0] ** 2 + c[1] ** 2 + c[2] ** 2 - along**2)
    if problem.kinematics == "crab":
        vg = along + smooth_max(disc, 0.0, 1e-2 * vmin**2) ** 0.5
    else:
        vg = V + along
    return vg, disc, ds / smooth_max(vg, 0.5 * vmin, 1e-2 * vmin)


def _march(problem: LegProblem, vmin: float, C, switches: list, D, ds):
    """``(vg, disc, dt, cx, cy)`` per segment; with snapshot switches, marched in time.

    ``C`` holds the current of each snapshot at the segment midpoints
    (``3·n_snap × (m−1)``). The march is one step function accumulated over the
    segments (``mapaccum``): the current of a segment is the one in force when
    it is entered.
    """
    import casadi as ca

    from armpa_opt.motion.solvers.casadi_model import blend

    d = (D[:, 0], D[:, 1], D[:, 2])
    if not switches:
        c = tuple(C[i, :].T for i in range(3))
        vg, disc, dt = _speed_terms(problem, vmin, c, d, ds)
        return vg, disc, dt, c[0], c[1]
    t, ds_k = ca.SX.sym("t"), ca.SX.sym("ds")
    d_k, c_k = ca.SX.sym("d", 3), ca.SX.sym("c", C.shape[0])
    fields = [tuple(c_k[3 * j + i] for i in range(3)) for j in range(C.shape[0] // 3)]
    cb = blend(fields, switches, t)
    vg, disc, dt = _speed_terms(problem, vmin, cb, [d_k[0], d_k[1], d_k[2]], ds_k)
    step = ca.Function("step", [t, ds_k, d_k, c_k], [t + dt, vg, disc, dt, cb[0], cb[1]])
    out = step.mapaccum("march", ds.shape[0])(problem.t0, ds.T, D.T, C)
    return tuple(o.T for o in out[1:])


def _clearance_constraints(problem: LegProblem, cfg: NLPConfig, P, dt, g: _Constraints) -> None:
    """Coast clearance of the interior samples; obstacle clearance at arrival times."""
    import casadi as ca

    from armpa_opt.motion.solvers.casadi_model import clearance_function, obstacle_functions

    m = P.shape[0]
    clr = clearance_function(problem, cfg.coast_interpolant)
    if clr is not None and m > 2:
        ends = problem.grid.clearance_at(np.stack([problem.start[:2], problem.goal[:2]]))
        margin = float(min(problem.coast_margin, 0.5 * max(float(ends.min()), 0.0)))
        xy = ca.horzcat(P[1:-1, 0], P[1:-1, 1]).T
        g.add(clr(xy).T, margin, math.inf)
    if len(problem.obstacles):
        times = problem.t0 + ca.cumsum(dt)
        horizon = 4.0 * problem.distance / problem.speed + 600.0
        for f, obs in obstacle_functions(problem, horizon):
            cen = f(times.T).T  # (m-1, 3)
            rad = obs.radius + obs.growth * ca.fmax(times - obs.t0, 0.0)
            dist2 = ca.sum2((P[1:, :] - cen) ** 2)
            g.add(dist2 - (rad + problem.obstacle_margin) ** 2, 0.0, math.inf)


def _leg_body(problem: LegProblem, cfg: NLPConfig, n_snap: int, switches: list[float]):
    """``body(X, C) -> (f, g)`` in SX and the bounds of ``g``.

    ``C`` (``3·n_snap × (m−1)``) holds the current of each snapshot at the segment
    midpoints; everything else of the NLP — objective, march, constraints — is
    written here from the decision vector ``X``.
    """
    import casadi as ca

    veh = problem.vehicle
    m = problem.basis.samples
    X = ca.SX.sym("X", problem.n_var)
    C = ca.SX.sym("C", 3 * n_snap, m - 1)
    P = _samples(problem, X)
    D = P[1:, :] - P[:-1, :]
    dx, dy = D[:, 0], D[:, 1]
    ds = ca.sqrt(dx**2 + dy**2 + D[:, 2] ** 2 + 1e-8)
    vmin = cfg.min_speed_fraction * problem.speed
    vg, disc, dt, cx, cy = _march(problem, vmin, C, switches, D, ds)
    g = _Constraints()
    if problem.kinematics == "crab":
        g.add(disc, vmin**2, math.inf)  # the crab angle exists
    g.add(vg, vmin, math.inf)  # positive ground speed
    # sway: horizontal cross-track current |v| <= v_max
    if math.isfinite(veh.sway_max):
        g.add((cy * dx - cx * dy) ** 2 / (dx**2 + dy**2 + 1e-8), -math.inf, veh.sway_max**2)
    # yaw rate: heading change between consecutive segments over the node time
    if m > 2 and math.isfinite(veh.yaw_rate_max):
        crs = dx[:-1] * dy[1:] - dy[:-1] * dx[1:]
        dot = dx[:-1] * dx[1:] + dy[:-1] * dy[1:]
        dpsi = ca.atan2(crs, dot + 1e-12)
        dtn = 0.5 * (dt[:-1] + dt[1:])
        g.add(dpsi**2 - (veh.yaw_rate_max * dtn) ** 2, -math.inf, 0.0)
    _clearance_constraints(problem, cfg, P, dt, g)
    obj = ca.sum1(dt) if problem.objective == "time" else ca.sum1(ds)  # (6-13) T = Σ ds/v_g
    body = ca.Function("leg", [X, C], [obj / problem.reference, ca.vertcat(*g.blocks)],
                       ["X", "C"], ["f", "g"])
    return body, np.array(g.lbg), np.array(g.ubg)


class _Model:
    """The NLP of one problem, built once and solved from several starts.

    The current enters as one mapped function call per snapshot (cached per
    field, :func:`~armpa_opt.motion.solvers.casadi_model.snapshot_function`)
    feeding an SX body with the rest of the model; one IPOPT instance serves
    every start, its time limit set per call through an iteration callback.
    Building checks ``deadline`` (a :func:`time.perf_counter` reading) between
    stages and raises :class:`_OutOfTime` once it has passed.
    """

    def __init__(self, problem: LegProblem, cfg: NLPConfig, deadline: float = math.inf):
        import casadi as ca

        from armpa_opt.motion.solvers.casadi_model import (
            DeadlineCallback,
            current_at,
            snapshot_function,
            snapshot_window,
        )

        self.problem = problem
        t_end = problem.t0 + 3.0 * problem.distance / problem.speed + 300.0
        ks, switches = snapshot_window(problem, t_end, cfg.current_mode)
        nodes = sum(snapshot_function(problem, k).n_nodes() for k in ks)
        _check_clock(deadline, "writing the current")
        body, self.lbg, self.ubg = _leg_body(problem, cfg, len(ks), switches)
        X = ca.MX.sym("X", problem.n_var)
        P = _samples(problem, X)
        mid = (0.5 * (P[1:, :] + P[:-1, :])).T  # 3 × (m−1) segment midpoints
        # a small current graph is expanded to SX (faster to evaluate), where the
        # first-order rewrite of current_at is not needed (nor supported)
        expand = nodes * (problem.basis.samples - 1) <= EXPAND_MAX_NODES
        first_order = cfg.hessian == "limited-memory" and not expand
        C = ca.vertcat(*current_at(problem, mid, ks, first_order))
        f, g = body(X, C)
        _check_clock(deadline, "writing the NLP")
        self.callback = DeadlineCallback(problem.n_var, len(self.lbg))
        self.opts = {
            # nothing reaches the terminal: no banner, no iteration log, and no
            # CasADi warning per failed evaluation
            "print_time": False,
            "show_eval_warnings": False,
            "expand": expand,
            "iteration_callback": self.callback,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": int(cfg.max_iter),
            "ipopt.tol": float(cfg.tol),
            "ipopt.acceptable_tol": 1e-5,
            "ipopt.hessian_approximation": cfg.hessian,
        }
        self._log = None
        if logger.isEnabledFor(logging.DEBUG):
            # IPOPT's iteration log goes to a file that run() hands on to logging
            fd, log_file = tempfile.mkstemp(prefix="ipopt-", suffix=".log")
            os.close(fd)
            weakref.finalize(self, _remove_quietly, log_file)
            self.opts.update({"ipopt.output_file": log_file, "ipopt.file_print_level": 5})
            self._log = [log_file, 0]
        self.nlp = {"x": X, "f": f, "g": g}
        self.solver = ca.nlpsol("leg", "ipopt", self.nlp, self.opts)
        _check_clock(deadline, "creating the IPOPT solver")

    def _emit_log(self) -> None:
        """Send what IPOPT logged since the last call to ``logging.debug``."""
        if self._log is None:
            return
        try:
            # IPOPT keeps the file open and appends: read from where we stopped
            with open(self._log[0], encoding="utf-8", errors="replace") as fh:
                fh.seek(self._log[1])
                text = fh.read()
                self._log[1] = fh.tell()
        except OSError:
            return
        if text.strip():
            logger.debug("IPOPT log (%s):\n%s", self.problem.name, text.rstrip())

    def run(self, x0: np.ndarray, deadline: float = math.inf
            ) -> tuple[np.ndarray, str, int, int]:
        """Solve from ``x0`` until ``deadline``: ``(x, return_status, iterations, f_evals)``."""
        p = self.problem
        self.callback.deadline, self.callback.fired = deadline, False
        sol = self.solver(x0=x0, lbx=p.lower, ubx=p.upper, lbg=self.lbg, ubg=self.ubg)
        self._emit_log()
        st = self.solver.stats()
        code = DEADLINE_STATUS if self.callback.fired else str(st.get("return_status", "unknown"))
        logger.debug("IPOPT %s: %s after %s iterations", p.name, code, st.get("iter_count"))
        x = np.asarray(sol["x"], dtype=float).reshape(-1)
        if not np.all(np.isfinite(x)):  # a failed solve may end on NaN: keep the start
            x = x0
        x = np.clip(x, p.lower, p.upper)
        return x, code, int(st.get("iter_count", 0)), int(st.get("n_call_nlp_f", 0))


def _check_clock(deadline: float, stage: str) -> None:
    if time.perf_counter() >= deadline:
        raise _OutOfTime(stage)


def _remove_quietly(path: str) -> None:
    try:
        os.remove(path)
    except OSError:
        pass


def _best(problem: LegProblem, candidates: list[np.ndarray]) -> tuple[np.ndarray, dict]:
    """The candidate with the best numpy cost, feasible ones first, and its metrics."""
    scored = [(path_metrics(problem, x), x) for x in candidates]
    met, x = min(scored, key=lambda mx: (not mx[0]["feasible"], mx[0]["cost"]))
    return x, met


def multistart(
    problem: LegProblem,
    cfg: NLPConfig,
    starts: list[np.ndarray],
    time_limit: float | None,
) -> RunOutcome:
    """Run IPOPT from each start; keep the best path by the numpy cost, feasible first.

    If the time limit passes before IPOPT can start, the better of the first two
    starts (the warm start or the straight leg) comes back with status ``TIME_LIMIT``.
    """
    if not starts:
        raise InputError("multistart: at least one start point is needed")
    deadline = math.inf if time_limit is None else time.perf_counter() + time_limit
    try:
        _check_clock(deadline, "starting")
        model = _Model(problem, cfg, deadline)
    except _OutOfTime as stop:
        x, _ = _best(problem, [np.clip(x0, problem.lower, problem.upper) for x0 in starts[:2]])
        return RunOutcome(x=x, status=Status.TIME_LIMIT, message=(
            f"time limit reached while {stop} (before IPOPT ran); returned the best start"),
            extra={"return_status": "not_started", "return_statuses": ()})
    best = None
    codes, iters, evals = [], 0, 0
    for i, x0 in enumerate(starts):
        if i > 0 and time.perf_counter() >= deadline:
            break
        x, code, it, ne = model.run(np.clip(x0, problem.lower, problem.upper), deadline)
        codes.append(code)
        iters += it
        evals += ne
        met = path_metrics(problem, x)
        key = (not met["feasible"], met["cost"])
        if best is None or key < best[0]:
            best = (key, x, code, met)
    _, x, code, met = best
    status = STATUS_MAP.get(code, Status.ERROR)
    if status in (Status.FEASIBLE, Status.ITERATION_LIMIT) and not met["feasible"]:
        # every start ran to its end and none reached a feasible path
        status = Status.INFEASIBLE
    if status is Status.TIME_LIMIT and not met["feasible"]:
        status = Status.ITERATION_LIMIT
    return RunOutcome(
        x=x, evaluations=evals, iterations=iters, status=status,
        message=f"IPOPT: {code}" + ("" if met["feasible"] else " (path violates a constraint)"),
        extra={"return_status": code, "return_statuses": tuple(codes)},
    )


def perturbed_starts(
    problem: LegProblem, rng: np.random.Generator, base: np.ndarray, k: int, spread: float
) -> list[np.ndarray]:
    """``k`` horizontal Gaussian perturbations of ``base`` (std ``spread`` × leg length)."""
    out = []
    scale = np.tile([spread * problem.distance] * 2 + [0.0], problem.basis.n_free)
    for _ in range(k):
        out.append(np.clip(base + rng.normal(size=base.shape) * scale, problem.lower,
                           problem.upper))
    return out


@REGISTRY.register("nlp-ipopt")
class NLPIpopt(MotionSolver):
    """Seeded IPOPT multistart over the control points."""

    stochastic: ClassVar[bool] = True  # the multistart's perturbed starts are seeded
    requires: ClassVar[tuple[str, ...]] = ("casadi",)
    # CasADi reports a failed function evaluation or solver set-up as RuntimeError
    backend_errors: ClassVar[tuple[type[Exception], ...]] = (RuntimeError,)
    budget_field: ClassVar[str] = "max_iter"
    Config = NLPConfig

    def _solve(self, problem, rng, time_limit, x0) -> RunOutcome:
        cfg = self.config
        starts = [] if x0 is None else [x0]
        starts.append(problem.straight())
        starts += perturbed_starts(
            problem, rng, problem.straight(), max(cfg.n_starts - len(starts), 0),
            cfg.start_spread,
        )
        return multistart(problem, cfg, starts[: max(cfg.n_starts, 1)], time_limit)


@dataclass(frozen=True, kw_only=True)
class HybridConfig(NLPConfig):
    """DE global search, then IPOPT from its best path.

    Attributes:
        de_pop_size: DE population.
        de_iterations: DE generations.
    """

    n_starts: int = 2
    de_pop_size: int = 60
    de_iterations: int = 60

    def __post_init__(self) -> None:
        super().__post_init__()
        check_int(self, "de_pop_size", 4)
        check_int(self, "de_iterations", 1)


@REGISTRY.register("hybrid")
class HybridNLP(MotionSolver):
    """``hybrid``: the book's DE result as warm start of the IPOPT planner."""

    stochastic: ClassVar[bool] = True
    requires: ClassVar[tuple[str, ...]] = ("casadi",)
    backend_errors: ClassVar[tuple[type[Exception], ...]] = (RuntimeError,)
    budget_field: ClassVar[str] = "de_iterations"
    Config = HybridConfig

    def _solve(self, problem, rng, time_limit, x0) -> RunOutcome:
        from armpa_opt.motion.solvers.metaheuristics import DEMotion

        cfg = self.config
        t_begin = time.perf_counter()
        de = DEMotion(pop_size=cfg.de_pop_size, iterations=cfg.de_iterations)
        de_out = de._solve(problem, rng, None if time_limit is None else 0.7 * time_limit, x0)
        remaining = None if time_limit is None else time_limit - (time.perf_counter() - t_begin)
        starts = [de_out.x, problem.straight()][: max(cfg.n_starts, 1)]
        nlp_out = multistart(problem, cfg, starts, remaining)
        # keep the DE path if IPOPT made it worse or infeasible
        c_de = evaluate(problem, de_out.x[None]).cost[0]
        c_nlp = evaluate(problem, nlp_out.x[None]).cost[0]
        met_nlp = path_metrics(problem, nlp_out.x)
        use_nlp = met_nlp["feasible"] and c_nlp <= c_de
        chosen = nlp_out if use_nlp else de_out
        return RunOutcome(
            x=chosen.x,
            evaluations=de_out.evaluations + nlp_out.evaluations,
            iterations=de_out.iterations + nlp_out.iterations,
            history=de_out.history,
            status=nlp_out.status if use_nlp else None,
            message=nlp_out.message + ("" if use_nlp else "; kept the DE path"),
            extra={**nlp_out.extra, "de_cost": float(c_de), "nlp_cost": float(c_nlp)},
        )
