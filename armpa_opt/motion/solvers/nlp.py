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
once per problem and re-use it for every start. IPOPT's return codes map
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


class _Model:
    """The NLP of one problem, built once and solved from several starts."""

    def __init__(self, problem: LegProblem, cfg: NLPConfig):
        import casadi as ca

        from armpa_opt.motion.solvers.casadi_model import (
            blend,
            clearance_function,
            current_snapshots,
            obstacle_functions,
        )

        self.problem = problem
        b = problem.basis
        V = problem.speed
        veh = problem.vehicle
        X = ca.SX.sym("X", problem.n_var)
        free = ca.reshape(X, 3, b.n_free).T  # rows: free control points
        M = np.asarray(b.matrix)
        const = np.outer(M[:, 0], problem.start) + np.outer(M[:, -1], problem.goal)
        P = ca.mtimes(ca.DM(M[:, 1:-1]), free) + ca.DM(const)  # (6-9) samples (m, 3)
        m = b.samples
        D = P[1:, :] - P[:-1, :]
        dx, dy, dz = D[:, 0], D[:, 1], D[:, 2]
        ds = ca.sqrt(dx**2 + dy**2 + dz**2 + 1e-8)
        mid = 0.5 * (P[1:, :] + P[:-1, :])
        t_end = problem.t0 + 3.0 * problem.distance / V + 300.0
        fields, switches = current_snapshots(
            problem, mid[:, 0], mid[:, 1], mid[:, 2], t_end, cfg.current_mode
        )
        vmin = cfg.min_speed_fraction * V

        def speed_terms(cx, cy, cz, dx, dy, dz, ds):
            along = (cx * dx + cy * dy + cz * dz) / ds
            cross2 = cx**2 + cy**2 + cz**2 - along**2
            if problem.kinematics == "crab":
                return along + ca.sqrt(V**2 - cross2), V**2 - cross2
            return V + along, V**2 - cross2

        if not switches:
            cx, cy, cz = fields[0]
            vg, disc = speed_terms(cx, cy, cz, dx, dy, dz, ds)
            dt = ds / vg
        else:
            # march: the current of a segment is the one in force when it is entered
            t, vgs, discs, dts, cs = problem.t0, [], [], [], []
            for k in range(m - 1):
                ck = blend(fields, switches, t, k)
                vg_k, disc_k = speed_terms(*ck, dx[k], dy[k], dz[k], ds[k])
                dt_k = ds[k] / vg_k
                vgs.append(vg_k)
                discs.append(disc_k)
                dts.append(dt_k)
                cs.append(ck)
                t = t + dt_k
            vg, disc, dt = ca.vertcat(*vgs), ca.vertcat(*discs), ca.vertcat(*dts)
            cx = ca.vertcat(*[c[0] for c in cs])
            cy = ca.vertcat(*[c[1] for c in cs])
        g, lbg, ubg = [], [], []

        def add(expr, lo, hi):
            n = expr.shape[0]
            g.append(expr)
            lbg.extend([lo] * n)
            ubg.extend([hi] * n)

        if problem.kinematics == "crab":
            add(disc, vmin**2, math.inf)  # the crab angle exists
        add(vg, vmin, math.inf)  # positive ground speed
        T = ca.sum1(dt)  # (6-13) T = sum ds / v_g
        # sway: horizontal cross-track current |v| <= v_max
        h2 = dx**2 + dy**2 + 1e-8
        if math.isfinite(veh.sway_max):
            add((cy * dx - cx * dy) ** 2 / h2, -math.inf, veh.sway_max**2)
        # yaw rate: heading change between consecutive segments over the node time
        if m > 2 and math.isfinite(veh.yaw_rate_max):
            crs = dx[:-1] * dy[1:] - dy[:-1] * dx[1:]
            dot = dx[:-1] * dx[1:] + dy[:-1] * dy[1:]
            dpsi = ca.atan2(crs, dot + 1e-12)
            dtn = 0.5 * (dt[:-1] + dt[1:])
            add(dpsi**2 - (veh.yaw_rate_max * dtn) ** 2, -math.inf, 0.0)
        # coast clearance on interior samples
        clr = clearance_function(problem, cfg.coast_interpolant)
        if clr is not None and m > 2:
            ends = problem.grid.clearance_at(np.stack([problem.start[:2], problem.goal[:2]]))
            margin = float(min(problem.coast_margin, 0.5 * max(float(ends.min()), 0.0)))
            xy = ca.horzcat(P[1:-1, 0], P[1:-1, 1]).T
            add(clr(xy).T, margin, math.inf)
        # obstacle clearance at each sample's arrival time
        if len(problem.obstacles):
            times = problem.t0 + ca.cumsum(dt)
            horizon = 4.0 * problem.distance / V + 600.0
            for f, obs in obstacle_functions(problem, horizon):
                cen = f(times.T).T  # (m-1, 3)
                rad = obs.radius + obs.growth * ca.fmax(times - obs.t0, 0.0)
                dist2 = ca.sum2((P[1:, :] - cen) ** 2)
                add(dist2 - (rad + problem.obstacle_margin) ** 2, 0.0, math.inf)
        obj = T if problem.objective == "time" else ca.sum1(ds)
        nlp = {"x": X, "f": obj / problem.reference, "g": ca.vertcat(*g)}
        # nothing reaches the terminal: no banner, no iteration log, and no CasADi
        # warning per NaN evaluation (IPOPT backtracks from those points by design)
        self.opts = {
            "print_time": False,
            "show_eval_warnings": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": int(cfg.max_iter),
            "ipopt.tol": float(cfg.tol),
            "ipopt.acceptable_tol": 1e-5,
            "ipopt.hessian_approximation": cfg.hessian,
        }
        self.nlp = nlp
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self._solvers: dict[float | None, object] = {}
        self._logs: dict[float | None, list] = {}

    def solver(self, wall: float | None):
        """The IPOPT solver (one per wall-time limit, built lazily)."""
        import casadi as ca

        key = None if wall is None else round(wall, 1)
        if key not in self._solvers:
            opts = dict(self.opts)
            if wall is not None:
                opts["ipopt.max_wall_time"] = max(float(wall), 0.1)
            if logger.isEnabledFor(logging.DEBUG):
                # IPOPT's iteration log goes to a file that run() hands on to logging
                fd, log_file = tempfile.mkstemp(prefix="ipopt-", suffix=".log")
                os.close(fd)
                weakref.finalize(self, _remove_quietly, log_file)
                opts["ipopt.output_file"] = log_file
                opts["ipopt.file_print_level"] = 5
                self._logs[key] = [log_file, 0]
            self._solvers[key] = ca.nlpsol("leg", "ipopt", self.nlp, opts)
        return self._solvers[key]

    def _emit_log(self, wall: float | None) -> None:
        """Send what IPOPT logged since the last call to ``logging.debug``."""
        entry = self._logs.get(None if wall is None else round(wall, 1))
        if entry is None:
            return
        try:
            # IPOPT keeps the file open and appends: read from where we stopped
            with open(entry[0], encoding="utf-8", errors="replace") as fh:
                fh.seek(entry[1])
                text = fh.read()
                entry[1] = fh.tell()
        except OSError:
            return
        if text.strip():
            logger.debug("IPOPT log (%s):\n%s", self.problem.name, text.rstrip())

    def run(self, x0: np.ndarray, wall: float | None) -> tuple[np.ndarray, str, int, int]:
        """Solve from ``x0``; returns ``(x, return_status, iterations, f_evals)``."""
        p = self.problem
        s = self.solver(wall)
        sol = s(x0=x0, lbx=p.lower, ubx=p.upper, lbg=self.lbg, ubg=self.ubg)
        self._emit_log(wall)
        st = s.stats()
        logger.debug("IPOPT %s: %s after %s iterations", p.name, st.get("return_status"),
                     st.get("iter_count"))
        x = np.clip(np.asarray(sol["x"]).reshape(-1), p.lower, p.upper)
        return x, str(st.get("return_status", "unknown")), int(st.get("iter_count", 0)), int(
            st.get("n_call_nlp_f", 0)
        )


def _remove_quietly(path: str) -> None:
    try:
        os.remove(path)
    except OSError:
        pass


def multistart(
    problem: LegProblem,
    cfg: NLPConfig,
    starts: list[np.ndarray],
    time_limit: float | None,
) -> RunOutcome:
    """Run IPOPT from each start; keep the best path by the numpy cost, feasible first."""
    if not starts:
        raise InputError("multistart: at least one start point is needed")
    t_begin = time.perf_counter()
    model = _Model(problem, cfg)
    best = None
    codes, iters, evals = [], 0, 0
    for i, x0 in enumerate(starts):
        remaining = None if time_limit is None else time_limit - (time.perf_counter() - t_begin)
        if remaining is not None and remaining <= 0 and i > 0:
            break
        x, code, it, ne = model.run(np.clip(x0, problem.lower, problem.upper), remaining)
        codes.append(code)
        iters += it
        evals += ne
        met = path_metrics(problem, x)
        key = (not met["feasible"], met["cost"])
        if best is None or key < best[0]:
            best = (key, x, code, met)
    _, x, code, met = best
    status = STATUS_MAP.get(code, Status.ERROR)
    if status is Status.FEASIBLE and not met["feasible"]:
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
