"""CasADi/IPOPT motion planner over the spline control points (SPEC 3.4).

Decision variables are the ``3n`` free control-point coordinates; the sample
points are the constant B-spline design matrix times them (6-9). The
objective is the travel time ``T_℘ = Σ ds_k / v_g,k`` (or the length), with
the ground speed of the chosen kinematics model and the current written
symbolically (:mod:`armpa_opt.motion.solvers.casadi_model`). Constraints:

* crab feasibility ``|υ|² − |c⊥|² ≥ δ``, ``v_g ≥ v_min`` and sway
  ``|v| ≤ v_max`` per segment of the time march;
* yaw rate ``|Δψ| ≤ ψ̇_max · Δt`` and track pitch ``|θ| ≤ θ_max`` per sample;
* coast clearance ``clr(p_k) ≥ margin`` through an interpolant of the
  distance field;
* obstacle clearance ``‖p_k − o(t_k)‖ ≥ r(t_k) + margin`` at each sample's
  arrival time ``t_k = t0 + Σ_{j<k} ds_j / v_g,j``;
* depth by bounds on the control points (a B-spline lies in the convex hull
  of its control points, so the samples stay in [depth_min, depth_max]);
  surge never exceeds ``|υ| ≤ u_max`` in either model.

Two things keep one IPOPT iteration cheap. The current, the costliest part
of every evaluation, is marched over a coarser sampling of the same spline
(``march_samples``; the travel time changes by a few hundredths of a
percent), while the geometric constraints stay at the problem's own samples,
which the metrics check, with arrival times interpolated between the march
nodes. And the per-sample yaw, pitch, coast and obstacle conditions are
merged into a few rows, each a smoothed minimum (log-sum-exp) over its
samples that is never weaker than the rows it replaces (``aggregate``).

IPOPT is local: ``nlp-ipopt`` runs a seeded multistart (straight leg plus
perturbations of it, and the warm start if given) and ``hybrid`` polishes a
DE result. In ``nlp-ipopt`` a short DE search on the metrics' own path cost
first moves every start to a nearby cheap (usually collision-free) path,
which saves IPOPT its long climb out of land and obstacles; the refined
starts are then polished cheapest first. Each IPOPT run is watched through
its iteration callback: it keeps the best constraint-satisfying iterate,
stops once that has stalled, and gives up on a start that stays clearly
behind an earlier one. Both solvers build the NLP and one IPOPT instance
once per problem and re-use them for every start; the time limit reaches
IPOPT through the same callback, and if the limit passes while the NLP is
still being built the best start comes back unsolved with status
``TIME_LIMIT``. The segment times are finite for every point (the crab root
and the ground speed are smoothed maxima), so legs where the current beats
the vehicle end feasible or infeasible rather than in a numerical error.
IPOPT's return codes map onto the common statuses through
:data:`STATUS_MAP`; the chosen point is re-evaluated with the numpy metrics,
which decide feasibility.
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

from armpa_opt.core.checks import check_choice, check_int, check_range
from armpa_opt.core.errors import ConfigError, InputError
from armpa_opt.core.result import Status
from armpa_opt.core.rng import SEED_LIMIT
from armpa_opt.motion.cost import evaluate
from armpa_opt.motion.metrics import path_metrics
from armpa_opt.motion.problem import LegProblem
from armpa_opt.motion.solvers.base import REGISTRY, MotionSolver, MotionSolverConfig, RunOutcome
from armpa_opt.motion.spline import SplineBasis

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
        n_starts: Multistart size: the warm start if given, the straight leg and
            perturbations of it.
        start_spread: Std of the start perturbations, fraction of the leg length.
        max_iter: IPOPT iteration limit per start.
        tol: IPOPT convergence tolerance (on the scaled problem: horizontal
            coordinates in leg lengths, depths in the depth range).
        hessian: ``"exact"`` or ``"limited-memory"``.
        coast_interpolant: ``"bspline"`` or ``"linear"``.
        min_speed_fraction: Lower bound on ``v_g`` (and on the crab root) as a
            fraction of ``|υ|``.
        current_mode: ``"piecewise"`` (snapshots blended by arrival time, a continuously
            varying field read at each segment's mid-time) or ``"start"`` (the field
            in force at the leg's start).
        current_interpolant: ``"linear"`` or ``"bspline"``: how a gridded (or a
            tabulated, continuously varying) current is read by the NLP. Linear is the
            field the metrics read and builds at once; CasADi's B-spline fit is smoother
            but takes seconds on a grid of 20³ and needs four points per axis.
        march_samples: Samples of the spline the current and the travel time are
            marched over, for legs with more than twice as many samples (``0``:
            always the leg's own samples).
        aggregate: Merge the per-sample yaw-rate, pitch, coast and obstacle
            constraints into a few smoothed-minimum rows (``False``: one row per
            sample).
        refine_iterations: Generations of the short DE search that refines every
            start on the path cost before IPOPT (``0``: none).
        refine_pop_size: Population of that search.
        refine_spread: Std of its initial perturbations of the start, fraction
            of the box width.
        stall_iter: A start stops once its best feasible objective has not
            fallen by more than 0.01 % for this many iterations (and it has run
            at least twice as many).
        race_iter: After this many iterations a start stops if it is still
            infeasible, or more than ``race_margin`` costlier than the best
            earlier start.
        race_margin: Relative margin of that comparison.

    Defaults, chosen on the ``ch6-s2`` legs: 3 starts; the current marched over
    30 samples; aggregated constraints; every start refined by 50 generations
    of a 30-strong DE; stall after 10 iterations; racing from iteration 20 with
    a 5 % margin; ``tol`` 1e-6.
    """

    n_starts: int = 3
    start_spread: float = 0.15
    max_iter: int = 300
    tol: float = 1e-6
    hessian: str = "limited-memory"
    coast_interpolant: str = "linear"
    min_speed_fraction: float = 0.1
    current_mode: str = "piecewise"
    current_interpolant: str = "linear"
    march_samples: int = 30
    aggregate: bool = True
    refine_iterations: int = 50
    refine_pop_size: int = 30
    refine_spread: float = 0.03
    stall_iter: int = 10
    race_iter: int = 20
    race_margin: float = 0.05

    def __post_init__(self) -> None:
        check_int(self, "n_starts", 1)
        check_int(self, "max_iter", 1)
        check_range(self, "start_spread", 0.0, 10.0)
        check_range(self, "tol", 1e-14, 1.0)
        check_range(self, "min_speed_fraction", 1e-3, 1.0)
        check_choice(self, "hessian", ("exact", "limited-memory"))
        check_choice(self, "coast_interpolant", ("bspline", "linear"))
        check_choice(self, "current_mode", ("piecewise", "start"))
        check_choice(self, "current_interpolant", ("bspline", "linear"))
        check_int(self, "march_samples", 0)
        if 0 < self.march_samples < 3:
            raise ConfigError("march_samples", f"must be 0 or >= 3, got {self.march_samples}")
        if not isinstance(self.aggregate, bool):
            raise ConfigError("aggregate", f"must be True or False, got {self.aggregate!r}")
        check_int(self, "refine_iterations", 0)
        check_int(self, "refine_pop_size", 4)
        check_range(self, "refine_spread", 0.0, 1.0)
        check_int(self, "stall_iter", 1)
        check_int(self, "race_iter", 1)
        check_range(self, "race_margin", 0.0, 10.0)


DEADLINE_STATUS = "Deadline_Reached"
"""Return code recorded when the iteration callback stopped IPOPT at the solve's time limit."""

STALL_STATUS = "Cost_Stalled"
"""Return code when a start was stopped because the path cost of its iterates stopped falling."""

BEHIND_STATUS = "Behind_Best_Start"
"""Return code when a start was stopped because it stayed clearly worse than an earlier one."""

STATUS_MAP[DEADLINE_STATUS] = Status.TIME_LIMIT
STATUS_MAP[STALL_STATUS] = Status.FEASIBLE
STATUS_MAP[BEHIND_STATUS] = Status.ITERATION_LIMIT

EXPAND_MAX_NODES = 50_000
"""Graphs whose current evaluations total at most this many nodes are expanded to SX."""

MU_INIT = 1e-4
"""IPOPT's initial barrier parameter (monotone strategy): small, so IPOPT stays near a
refined start instead of first pushing the path away from every constraint."""

AGGREGATE_SHARPNESS = 1.0
"""``ρ`` (per metre) of the smoothed minimum over coast and obstacle clearances: a
merged row asks for at most ``log(k)/ρ`` metres more than the tightest of its ``k``
samples (about ``log(n)/ρ`` where ``n`` of them are equally tight, less otherwise)."""

AGGREGATE_SHARPNESS_RATIO = 50.0
"""``ρ`` of the smoothed minimum over the yaw-rate and pitch margins, which are
measured as fractions of the limit at the leg's nominal sample spacing."""

COAST_WINDOW = 12
"""Consecutive samples merged into one coast-clearance row (obstacles: one row each)."""

OBSTACLE_SLACK = 0.5
"""Metres added to the obstacle margin, covering the interpolated arrival times."""

STALL_TOL = 1e-4
"""Relative fall of the best objective that counts as progress (see ``stall_iter``)."""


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

    def add_soft(self, margin, rho: float, window: int) -> None:
        """``margin ≥ 0`` as one smoothed minimum per run of ``window`` rows.

        ``-log Σ exp(-ρ·margin_j) / ρ`` never exceeds the smallest margin of its run,
        so each aggregated row is at least as strict as the rows it replaces (it
        asks for up to ``log(window)/ρ`` more where all are equally tight).
        """
        import casadi as ca

        n = margin.shape[0]
        for a in range(0, n, window):
            block = -rho * margin[a:min(a + window, n)]
            self.blocks.append(-ca.logsumexp(block) / rho)
            self.lbg.append(0.0)
            self.ubg.append(math.inf)


def _samples(problem: LegProblem, X, basis: SplineBasis | None = None):
    """(6-9) the sample points ``(m, 3)``: the design matrix times the free control points.

    ``basis`` samples the same spline at other parameters (default: the problem's).
    """
    import casadi as ca

    b = problem.basis if basis is None else basis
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
    # blended at the segment's mid-time (still-water estimate): where the numpy march
    # cuts a segment at a snapshot change, the smoothed step falls inside it too
    cb = blend(fields, switches, t + 0.5 * ds_k / problem.speed)
    vg, disc, dt = _speed_terms(problem, vmin, cb, [d_k[0], d_k[1], d_k[2]], ds_k)
    step = ca.Function("step", [t, ds_k, d_k, c_k], [t + dt, vg, disc, dt, cb[0], cb[1]])
    out = step.mapaccum("march", ds.shape[0])(problem.t0, ds.T, D.T, C)
    return tuple(o.T for o in out[1:])


def _continuous_current(problem: LegProblem, cfg: NLPConfig, P, t_end: float):
    """The current at each segment's midpoint at its mid-time, ``3 × (m−1)`` (MX).

    A continuously varying field is read where the numpy march reads it: at the
    midpoint, at ``t_k + dt_k/2`` (one predictor step from the speed at ``t_k``, one
    corrector), marched over the segments by ``mapaccum``. The body then computes the
    segment times from this current with the same formula, so its times are the ones
    the current was read at.
    """
    import casadi as ca

    from armpa_opt.motion.solvers.casadi_model import time_function

    F = time_function(problem.current, problem, cfg.current_interpolant, t_end)
    vmin = cfg.min_speed_fraction * problem.speed
    t, ds_k = ca.SX.sym("t"), ca.SX.sym("ds")
    d_k, m_k = ca.SX.sym("d", 3), ca.SX.sym("mid", 3)
    d = [d_k[0], d_k[1], d_k[2]]
    c0 = F(m_k, t)
    _, _, dt0 = _speed_terms(problem, vmin, [c0[0], c0[1], c0[2]], d, ds_k)
    c1 = F(m_k, t + 0.5 * dt0)
    _, _, dt1 = _speed_terms(problem, vmin, [c1[0], c1[1], c1[2]], d, ds_k)
    step = ca.Function("step_t", [t, ds_k, d_k, m_k], [t + dt1, c1])
    D = P[1:, :] - P[:-1, :]
    ds = ca.sqrt(D[:, 0] ** 2 + D[:, 1] ** 2 + D[:, 2] ** 2 + 1e-8)
    mid = 0.5 * (P[1:, :] + P[:-1, :])
    out = step.mapaccum("march_t", D.shape[0])(problem.t0, ds.T, D.T, mid.T)
    return out[1]


def _clearance_constraints(problem: LegProblem, cfg: NLPConfig, P, times,
                           g: _Constraints) -> None:
    """Coast clearance of the interior samples; obstacle clearance at arrival times.

    ``times`` (``(m−1) × 1``) are the arrival times of samples ``1 … m−1``.
    """
    import casadi as ca

    from armpa_opt.motion.solvers.casadi_model import clearance_function, obstacle_centres

    m = P.shape[0]
    clr = clearance_function(problem, cfg.coast_interpolant)
    if clr is not None and m > 2:
        ends = problem.grid.clearance_at(np.stack([problem.start[:2], problem.goal[:2]]))
        margin = float(min(problem.coast_margin, 0.5 * max(float(ends.min()), 0.0)))
        xy = ca.horzcat(P[1:-1, 0], P[1:-1, 1]).T
        if cfg.aggregate:
            g.add_soft(clr(xy).T - margin, AGGREGATE_SHARPNESS, COAST_WINDOW)
        else:
            g.add(clr(xy).T, margin, math.inf)
    if len(problem.obstacles):
        horizon = 4.0 * problem.distance / problem.speed + 600.0
        margin = problem.obstacle_margin + OBSTACLE_SLACK
        for cen, obs in obstacle_centres(problem, horizon, times):  # cen: (m-1, 3)
            rad = obs.radius + obs.growth * ca.fmax(times - obs.t0, 0.0)
            dist = ca.sqrt(ca.sum2((P[1:, :] - cen) ** 2) + 1.0)
            if cfg.aggregate:
                g.add_soft(dist - (rad + margin), AGGREGATE_SHARPNESS, m)
            else:
                g.add(dist - (rad + margin), 0.0, math.inf)  # clearance, m


def _time_interpolation(fine: SplineBasis, coarse: SplineBasis) -> np.ndarray:
    """``W`` with ``t_fine = W @ t_coarse``: linear interpolation in the spline parameter."""
    uc, uf = np.asarray(coarse.params), np.asarray(fine.params)
    j = np.clip(np.searchsorted(uc, uf, side="right") - 1, 0, len(uc) - 2)
    w = (uf - uc[j]) / (uc[j + 1] - uc[j])
    W = np.zeros((len(uf), len(uc)))
    W[np.arange(len(uf)), j] = 1.0 - w
    W[np.arange(len(uf)), j + 1] = w
    return W


def _leg_body(problem: LegProblem, cfg: NLPConfig, n_snap: int, switches: list[float],
              march: SplineBasis):
    """``body(X, C) -> (f, g)`` in SX and the bounds of ``g``.

    The time march, and with it the objective and the constraints that need the
    current (crab angle, ground speed, sway), runs over the segments of the
    ``march`` sampling of the spline; ``C`` (``3·n_snap × (m_c−1)``) holds the
    current of each snapshot at their midpoints. The geometric constraints (yaw
    rate, pitch, coast and obstacle clearance) are written at the problem's own
    samples, the ones the metrics check, with arrival times interpolated between
    the march nodes. With ``march`` the problem's own basis both coincide.
    """
    import casadi as ca

    veh = problem.vehicle
    X = ca.SX.sym("X", problem.n_var)
    C = ca.SX.sym("C", 3 * n_snap, march.samples - 1)
    same = march.samples == problem.basis.samples
    Pc = _samples(problem, X, march)
    Dc = Pc[1:, :] - Pc[:-1, :]
    dxc, dyc = Dc[:, 0], Dc[:, 1]
    dsc = ca.sqrt(dxc**2 + dyc**2 + Dc[:, 2] ** 2 + 1e-8)
    vmin = cfg.min_speed_fraction * problem.speed
    vg, disc, dt, cx, cy = _march(problem, vmin, C, switches, Dc, dsc)
    g = _Constraints()
    if problem.kinematics == "crab":
        g.add(disc, vmin**2, math.inf)  # the crab angle exists
    g.add(vg, vmin, math.inf)  # positive ground speed
    # sway: horizontal cross-track current |v| <= v_max
    if math.isfinite(veh.sway_max):
        g.add((cy * dxc - cx * dyc) ** 2 / (dxc**2 + dyc**2 + 1e-8), -math.inf, veh.sway_max**2)
    # the problem's samples and their arrival times
    if same:
        P, D, dtf = Pc, Dc, dt
        times = problem.t0 + ca.cumsum(dt)
    else:
        P = _samples(problem, X)
        D = P[1:, :] - P[:-1, :]
        node_t = ca.vertcat(0, ca.cumsum(dt))
        t_all = ca.mtimes(ca.DM(_time_interpolation(problem.basis, march)), node_t)
        dtf = t_all[1:] - t_all[:-1]
        times = problem.t0 + t_all[1:]
    m = P.shape[0]
    dx, dy = D[:, 0], D[:, 1]
    # yaw rate: heading change between consecutive segments over the node time
    if m > 2 and math.isfinite(veh.yaw_rate_max):
        crs = dx[:-1] * dy[1:] - dy[:-1] * dx[1:]
        dot = dx[:-1] * dx[1:] + dy[:-1] * dy[1:]
        dpsi = ca.atan2(crs, dot + 1e-12)
        dtn = 0.5 * (dtf[:-1] + dtf[1:])
        if cfg.aggregate:
            ref = (veh.yaw_rate_max * problem.distance / (m - 1) / problem.speed) ** 2
            g.add_soft(((veh.yaw_rate_max * dtn) ** 2 - dpsi**2) / ref,
                       AGGREGATE_SHARPNESS_RATIO, m)
        else:
            g.add(dpsi**2 - (veh.yaw_rate_max * dtn) ** 2, -math.inf, 0.0)
    # track pitch |θ| <= θ_max, θ = atan2(-dz, |dxy|): dz² <= tan²θ_max · |dxy|²
    pitch_max = float(veh.pitch_max)
    if math.isfinite(pitch_max) and pitch_max < 0.5 * math.pi:
        lim = math.tan(pitch_max) ** 2 * (dx**2 + dy**2) - D[:, 2] ** 2
        if cfg.aggregate:
            ref = math.tan(pitch_max) ** 2 * (problem.distance / (m - 1)) ** 2
            g.add_soft(lim / ref, AGGREGATE_SHARPNESS_RATIO, m)
        else:
            g.add(lim, 0.0, math.inf)
    _clearance_constraints(problem, cfg, P, times, g)
    if problem.objective == "time":
        obj = ca.sum1(dt)  # (6-13) T = Σ ds/v_g
    else:
        obj = ca.sum1(ca.sqrt(ca.sum2(D**2) + 1e-8))
    body = ca.Function("leg", [X, C], [obj / problem.reference, ca.vertcat(*g.blocks)],
                       ["X", "C"], ["f", "g"])
    return body, np.array(g.lbg), np.array(g.ubg)


class _Model:
    """The NLP of one problem, built once and solved from several starts.

    The current enters as one mapped function call per snapshot (cached per
    field, :func:`~armpa_opt.motion.solvers.casadi_model.snapshot_function`)
    feeding an SX body with the rest of the model; one IPOPT instance serves
    every start, its time limit set per call through an iteration callback that
    also follows the run (:class:`_Tracker`).
    Building checks ``deadline`` (a :func:`time.perf_counter` reading) between
    stages and raises :class:`_OutOfTime` once it has passed.
    """

    def __init__(self, problem: LegProblem, cfg: NLPConfig, deadline: float = math.inf):
        import casadi as ca

        from armpa_opt.motion.solvers.casadi_model import (
            DeadlineCallback,
            current_at,
            is_continuous,
            snapshot_function,
            snapshot_window,
        )

        self.problem = problem
        t_end = problem.t0 + 3.0 * problem.distance / problem.speed + 300.0
        continuous = is_continuous(problem, cfg.current_mode)
        ks, switches = snapshot_window(problem, t_end, cfg.current_mode)
        nodes = (0 if continuous
                 else sum(snapshot_function(problem, k).n_nodes() for k in ks))
        _check_clock(deadline, "writing the current")
        march = march_basis(problem, cfg)
        body, self.lbg, self.ubg = _leg_body(problem, cfg, len(ks), switches, march)
        X = ca.MX.sym("X", problem.n_var)
        P = _samples(problem, X, march)
        mid = (0.5 * (P[1:, :] + P[:-1, :])).T  # 3 × (m_c−1) segment midpoints
        # a small current graph is expanded to SX (faster to evaluate), where the
        # first-order rewrite of current_at is not needed (nor supported)
        expand = nodes * (march.samples - 1) <= EXPAND_MAX_NODES
        first_order = cfg.hessian == "limited-memory" and not expand
        if continuous:
            C = _continuous_current(problem, cfg, P, t_end)
        else:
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
            # a small, monotonically falling barrier keeps IPOPT near a good start
            # instead of first pushing the path away from every constraint
            "ipopt.mu_strategy": "monotone",
            "ipopt.mu_init": MU_INIT,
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
        # IPOPT works on x / scale: horizontal coordinates in leg lengths, depths in
        # the depth range, so that its tolerances and step rules see numbers of order one
        self.scale = variable_scale(problem)
        Z = ca.MX.sym("Z", problem.n_var)
        fz, gz = ca.Function("fg", [X], [f, g])(Z * ca.DM(self.scale))
        self.solver = ca.nlpsol("leg", "ipopt", {"x": Z, "f": fz, "g": gz}, self.opts)
        self.tracker = _Tracker(problem, self.scale, cfg, self.lbg, self.ubg)
        self.callback.monitor = self.tracker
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

    def run(self, x0: np.ndarray, deadline: float = math.inf, incumbent: float | None = None
            ) -> tuple[np.ndarray, str, int, int]:
        """Solve from ``x0`` until ``deadline``: ``(x, return_status, iterations, f_evals)``.

        ``x`` is the cheapest by the path cost of IPOPT's last point, the best
        feasible iterate and ``x0``; ``incumbent`` (the best cost of earlier starts)
        lets the run stop early once it is clearly worse (see :class:`_Tracker`).
        """
        p = self.problem
        self.callback.deadline, self.callback.fired = deadline, False
        self.callback.halted = False
        self.tracker.reset(incumbent)
        s = self.scale
        sol = self.solver(x0=x0 / s, lbx=p.lower / s, ubx=p.upper / s, lbg=self.lbg,
                          ubg=self.ubg)
        self._emit_log()
        st = self.solver.stats()
        if self.callback.fired:
            code = DEADLINE_STATUS
        elif self.callback.halted:
            code = self.tracker.reason
        else:
            code = str(st.get("return_status", "unknown"))
        logger.debug("IPOPT %s: %s after %s iterations", p.name, code, st.get("iter_count"))
        x = np.asarray(sol["x"], dtype=float).reshape(-1) * s
        if not np.all(np.isfinite(x)):  # a failed solve may end on NaN: keep the start
            x = x0
        x = np.clip(x, p.lower, p.upper)
        # the cheapest by the path cost of: IPOPT's last point, the best iterate kept, the start
        cands = [x, x0] if self.tracker.best_z is None else [
            x, np.clip(self.tracker.best_z * s, p.lower, p.upper), x0]
        x = cands[int(np.argmin(p.cost(np.stack(cands))))]
        return x, code, int(st.get("iter_count", 0)), int(st.get("n_call_nlp_f", 0))


def variable_scale(problem: LegProblem) -> np.ndarray:
    """Metres per unit of IPOPT's variables: the leg length across, the depth range down."""
    length = max(float(problem.distance), 1.0)
    veh = problem.vehicle
    depth = float(veh.depth_max - veh.depth_min)
    return np.tile([length, length, depth if math.isfinite(depth) and depth > 0 else length],
                   problem.basis.n_free)


def march_basis(problem: LegProblem, cfg: NLPConfig) -> SplineBasis:
    """The sampling of the spline the NLP marches the current over (see ``march_samples``).

    A coarser march only pays where it at least halves the segments; other legs
    march over their own samples.
    """
    b = problem.basis
    m = int(cfg.march_samples)
    if m < 3 or b.samples <= 2 * m:
        return b
    return SplineBasis(b.n_free, b.degree, m)


class _Tracker:
    """Follows one IPOPT run by its iterates' objective and constraint violation.

    Keeps the best iterate that satisfies the NLP's constraints (lowest
    objective) and stops the run once that has not improved by more than
    :data:`STALL_TOL` (relative) for ``stall_iter`` iterations. Given an
    ``incumbent`` (the path cost of an earlier start) it also stops the run after
    ``race_iter`` iterations if there is still no such iterate or the best is more
    than ``race_margin`` (relative) above the incumbent. Only what IPOPT hands the
    iteration callback is used; the path cost of the metrics is computed once per
    run, for the candidates it ends with.
    """

    VIOLATION_TOL = 1e-6
    """Largest constraint violation (in the units of each constraint) of a kept iterate."""

    def __init__(self, problem: LegProblem, scale: np.ndarray, cfg: NLPConfig,
                 lbg: np.ndarray, ubg: np.ndarray):
        self.problem, self.scale, self.cfg = problem, scale, cfg
        self.lbg, self.ubg = lbg, ubg
        self.reset(None)

    def reset(self, incumbent: float | None) -> None:
        self.incumbent = incumbent
        self.it, self.last_gain = 0, 0
        self.best_f, self.best_z = math.inf, None
        self.reason = None

    def __call__(self, z: np.ndarray, f: float, g: np.ndarray) -> bool:
        cfg = self.cfg
        self.it += 1
        viol = max(float(np.max(self.lbg - g, initial=0.0)),
                   float(np.max(g - self.ubg, initial=0.0)))
        if viol <= self.VIOLATION_TOL and math.isfinite(f):
            if f < self.best_f - STALL_TOL * abs(self.best_f):
                self.last_gain = self.it
            if f < self.best_f:
                self.best_f, self.best_z = f, z.copy()
        racing = self.incumbent is not None and self.it >= cfg.race_iter
        if self.best_z is None:
            if racing:  # still infeasible while an earlier start has a path
                self.reason = BEHIND_STATUS
        elif self.it >= 2 * cfg.stall_iter and self.it - self.last_gain >= cfg.stall_iter:
            self.reason = STALL_STATUS
        elif racing and self.best_f * self.problem.reference > self.incumbent * (
                1.0 + cfg.race_margin):
            self.reason = BEHIND_STATUS
        return self.reason is not None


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


def refine_start(problem: LegProblem, cfg: NLPConfig, rng: np.random.Generator,
                 x0: np.ndarray, time_limit: float | None) -> tuple[np.ndarray, int]:
    """A short DE search on the path cost around ``x0``: its best point and the evaluations.

    The population is ``x0`` and Gaussian perturbations of it (``refine_spread`` ×
    the box width), so the result is never costlier than ``x0`` and usually a
    collision-free path near it, which IPOPT then only has to polish.
    """
    from armpa_opt.motion.solvers.base import counted, initial_population
    from armpa_opt.optim import DEConfig, minimize

    init = initial_population(problem, rng, cfg.refine_pop_size, x0, straight=False,
                              spread=cfg.refine_spread, warm_fraction=1.0)
    fun, count = counted(problem.cost)
    res = minimize(DEConfig(pop_size=cfg.refine_pop_size, iterations=cfg.refine_iterations,
                            cr=0.4), fun, problem.lower, problem.upper, rng, init=init,
                   time_limit=time_limit)
    return np.asarray(res.x, dtype=float), count[0]


def multistart(
    problem: LegProblem,
    cfg: NLPConfig,
    starts: list[np.ndarray],
    time_limit: float | None,
    rng: np.random.Generator | None = None,
) -> RunOutcome:
    """Run IPOPT from each start; keep the best path by the numpy cost, feasible first.

    With ``rng`` (and ``refine_iterations > 0``) every start is first refined by
    :func:`refine_start`, and the refined starts are polished cheapest first, each
    racing the best path found so far (see :class:`_Tracker`). If the time limit
    passes before IPOPT can start, the better of the first two starts (the warm
    start or the straight leg) comes back with status ``TIME_LIMIT``.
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
    codes, iters, evals, start_iters = [], 0, 0, []
    starts = [np.clip(x0, problem.lower, problem.upper) for x0 in starts]
    if rng is not None and cfg.refine_iterations > 0:
        # refine every start first (cheap), then polish the cheapest first, so the
        # later, costlier ones race against a good incumbent
        refined = []
        for x0 in starts:
            if refined and time.perf_counter() >= deadline:
                break
            left = None if time_limit is None else max(deadline - time.perf_counter(), 0.0)
            xr, n_de = refine_start(problem, cfg, rng, x0, left)
            evals += n_de
            refined.append(xr)
        order = np.argsort(problem.cost(np.stack(refined)), kind="stable")
        starts = [refined[k] for k in order]
    for i, x0 in enumerate(starts):
        if i > 0 and time.perf_counter() >= deadline:
            break
        incumbent = None if best is None or best[0][0] else best[0][1]
        x, code, it, ne = model.run(x0, deadline, incumbent)
        codes.append(code)
        start_iters.append(it)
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
        extra={"return_status": code, "return_statuses": tuple(codes),
               "start_iterations": tuple(start_iters)},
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


class CasadiSolver(MotionSolver):
    """Base of the planners that run IPOPT through CasADi."""

    stochastic: ClassVar[bool] = True  # their multistarts' perturbed starts are seeded
    requires: ClassVar[tuple[str, ...]] = ("casadi",)
    # CasADi reports a failed function evaluation or solver set-up as RuntimeError
    backend_errors: ClassVar[tuple[type[Exception], ...]] = (RuntimeError,)
    budget_field: ClassVar[str] = "max_iter"


@REGISTRY.register("nlp-ipopt")
class NLPIpopt(CasadiSolver):
    """Seeded IPOPT multistart over the control points."""

    Config = NLPConfig

    def _solve(self, problem, rng, time_limit, x0) -> RunOutcome:
        cfg = self.config
        starts = [] if x0 is None else [x0]
        starts.append(problem.straight())
        starts += perturbed_starts(
            problem, rng, problem.straight(), max(cfg.n_starts - len(starts), 0),
            cfg.start_spread,
        )
        return multistart(problem, cfg, starts[: max(cfg.n_starts, 1)], time_limit, rng)


@dataclass(frozen=True, kw_only=True)
class HybridConfig(NLPConfig):
    """DE global search, then the IPOPT multistart from its best path.

    The multistart's starts are the DE path, the straight leg and perturbations
    of it (``n_starts`` in all, 3 by default), refined and polished as in
    ``nlp-ipopt``.

    Attributes:
        de_pop_size: DE population.
        de_iterations: DE generations.
    """

    n_starts: int = 3
    de_pop_size: int = 60
    de_iterations: int = 60

    def __post_init__(self) -> None:
        super().__post_init__()
        check_int(self, "de_pop_size", 4)
        check_int(self, "de_iterations", 1)


@REGISTRY.register("hybrid")
class HybridNLP(CasadiSolver):
    """``hybrid``: the book's DE result as warm start of the IPOPT planner."""

    budget_field: ClassVar[str] = "de_iterations"
    Config = HybridConfig

    def _solve(self, problem, rng, time_limit, x0) -> RunOutcome:
        from armpa_opt.motion.solvers.metaheuristics import DEMotion

        cfg = self.config
        t_begin = time.perf_counter()
        # DE runs through the solver contract, on a seed drawn from this run's generator
        de = DEMotion(pop_size=cfg.de_pop_size, iterations=cfg.de_iterations).solve(
            problem, seed=int(rng.integers(SEED_LIMIT)),
            time_limit=None if time_limit is None else 0.7 * time_limit, warm_start=x0,
        )
        x_de = de.solution.x
        remaining = None if time_limit is None else time_limit - (time.perf_counter() - t_begin)
        starts = [x_de, problem.straight()]
        starts += perturbed_starts(problem, rng, problem.straight(),
                                   max(cfg.n_starts - len(starts), 0), cfg.start_spread)
        starts = starts[: max(cfg.n_starts, 1)]
        nlp_out = multistart(problem, cfg, starts, remaining, rng)
        # keep the DE path if IPOPT made it worse or infeasible
        c_de = evaluate(problem, x_de[None]).cost[0]
        c_nlp = evaluate(problem, nlp_out.x[None]).cost[0]
        met_nlp = path_metrics(problem, nlp_out.x)
        use_nlp = met_nlp["feasible"] and c_nlp <= c_de
        return RunOutcome(
            x=nlp_out.x if use_nlp else x_de,
            evaluations=de.stats.evaluations + nlp_out.evaluations,
            iterations=de.stats.iterations + nlp_out.iterations,
            history=de.stats.history,
            status=nlp_out.status if use_nlp else None,
            message=nlp_out.message + ("" if use_nlp else "; kept the DE path"),
            extra={**nlp_out.extra, "de_cost": float(c_de), "nlp_cost": float(c_nlp)},
        )
