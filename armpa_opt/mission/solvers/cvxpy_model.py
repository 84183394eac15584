"""Independent cross-check: a single-commodity-flow orienteering model in cvxpy.

Unlike the MTZ MIP and the CP-SAT circuit, connectivity is enforced by a flow:
S emits one unit for every visited node, each visited node absorbs one unit,
and flow may only use chosen arcs. Solved by HiGHS (``cp.HIGHS``, via highspy)
or, failing that, SciPy's ``milp`` (``cp.SCIPY``).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.core.result import SolveResult, Status
from armpa_opt.core.solver import SolverConfig, Timer
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.solvers.arcs import ArcData, route_from_arcs
from armpa_opt.mission.solvers.base import REGISTRY, ExactMissionSolver, Routes, route_result

logger = logging.getLogger(__name__)

STATUS_MAP = {
    "optimal": Status.OPTIMAL,
    "optimal_inaccurate": Status.FEASIBLE,
    "infeasible": Status.INFEASIBLE,
    "infeasible_inaccurate": Status.INFEASIBLE,
    "unbounded": Status.ERROR,
    "unbounded_inaccurate": Status.ERROR,
    "user_limit": Status.TIME_LIMIT,
    "infeasible_or_unbounded": Status.INFEASIBLE,
}
"""cvxpy problem status -> common status."""


@dataclass(frozen=True, kw_only=True)
class CvxpyConfig(SolverConfig):
    """Settings of the cvxpy model.

    Attributes:
        backend: ``"HIGHS"``, ``"SCIPY"`` or ``"auto"`` (HiGHS if installed).
    """

    backend: str = "auto"

    def __post_init__(self) -> None:
        if self.backend not in ("auto", "HIGHS", "SCIPY"):
            raise ConfigError("backend", f"must be auto, HIGHS or SCIPY, got {self.backend!r}")


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Send native output on file descriptor 1 to ``logging.debug``.

    HiGHS prints a banner on first use whatever its options say; this keeps it out
    of the terminal (and ``--json`` output of the CLI a single clean line).
    """
    # native libraries write to descriptor 1 whatever Python's sys.stdout is
    fd = 1
    sys.stdout.flush()
    try:
        saved = os.dup(fd)
    except OSError:  # no descriptor 1 at all: nothing can reach a terminal
        yield
        return
    try:
        with tempfile.TemporaryFile(mode="w+b") as sink:
            os.dup2(sink.fileno(), fd)
            try:
                yield
            finally:
                sys.stdout.flush()
                os.dup2(saved, fd)
                sink.seek(0)
                text = sink.read().decode("utf-8", errors="replace").strip()
                if text:
                    logger.debug("cvxpy backend output:\n%s", text)
    finally:
        os.close(saved)


@REGISTRY.register("milp-cvxpy")
class CvxpySolver(ExactMissionSolver):
    """Single-commodity-flow MILP written in cvxpy (HiGHS or SciPy backend)."""

    requires = ("cvxpy",)
    Config = CvxpyConfig

    def _solve_model(self, problem: MissionProblem, data: ArcData, *, seed: int | None,
                     time_limit: float | None, timer: Timer, warm_start: Routes) -> SolveResult:
        import cvxpy as cp

        cfg: CvxpyConfig = self.config  # type: ignore[assignment]
        backend = cfg.backend
        if backend == "auto":
            backend = "HIGHS" if "HIGHS" in cp.installed_solvers() else "SCIPY"
        if not len(data.arcs):  # a depot tour with no arc in the budget: the depot alone
            return route_result(self.name, problem, route_from_arcs(data, []),
                                status=Status.OPTIMAL, bound=float(data.node_score[0]),
                                message="no arc fits the budget")
        idx = {node: i for i, node in enumerate(data.nodes)}
        n, m = len(data.nodes), len(data.arcs)
        # incidence: out_mat[i, a] = 1 if arc a leaves node i, in_mat likewise
        out_mat, in_mat = np.zeros((n, m)), np.zeros((n, m))
        for a, (i, j) in enumerate(data.arcs):
            out_mat[idx[i], a] = 1.0
            in_mat[idx[j], a] = 1.0
        x = cp.Variable(m, boolean=True)
        y = cp.Variable(n, boolean=True)
        f = cp.Variable(m, nonneg=True)
        first = 1 if data.tour else 2  # S (and D) lead data.nodes
        interior = np.arange(first, n)
        if data.tour:  # leave the depot at most once and come back as often
            cons = [y[0] == 1, out_mat[0] @ x <= 1, out_mat[0] @ x == in_mat[0] @ x]
        else:
            cons = [
                y[0] == 1,
                y[1] == 1,
                out_mat[0] @ x == 1,  # leave S once
                in_mat[1] @ x == 1,  # enter D once
            ]
        if n > first:
            # degree: visited interior nodes are entered and left once
            cons += [in_mat[interior] @ x == y[interior], out_mat[interior] @ x == y[interior]]
        # single-commodity flow from S: every visited node other than S absorbs one unit
        cons += [f <= (n - 1) * x, (in_mat[1:] - out_mat[1:]) @ f == y[1:]]
        # each undirected edge in at most one direction
        pos = {arc: a for a, arc in enumerate(data.arcs)}
        pairs = [(a, pos[(j, i)]) for (i, j), a in pos.items() if i < j and (j, i) in pos]
        if pairs:
            p = np.array(pairs)
            cons.append(x[p[:, 0]] + x[p[:, 1]] <= 1)
        # (5-4)/(5-5) budget
        cons.append(data.arc_time @ x <= data.budget)
        objective = cp.Maximize(data.arc_weight @ x + data.node_score @ y)
        prob = cp.Problem(objective, cons)
        opts: dict = {}
        if time_limit is not None:
            opts = {"time_limit": max(time_limit - timer.elapsed(), 0.1)}
        try:
            with _quiet_stdout():
                prob.solve(solver=getattr(cp, backend), **opts)
        except cp.error.SolverError as exc:
            return route_result(self.name, problem, None, status=Status.ERROR, message=str(exc))
        status = STATUS_MAP.get(prob.status, Status.ERROR)
        route = None
        if x.value is not None and status in (Status.OPTIMAL, Status.FEASIBLE, Status.TIME_LIMIT):
            chosen = [arc for arc, v in zip(data.arcs, x.value, strict=True) if v > 0.5]
            route = route_from_arcs(data, chosen)
        if route is None and status.has_solution:
            status = Status.TIME_LIMIT if status is Status.TIME_LIMIT else Status.ERROR
        # cvxpy exposes no MIP dual bound: report one only when optimality is proven
        bound = float(prob.value) if status is Status.OPTIMAL else math.nan
        return route_result(
            self.name,
            problem,
            route,
            status=status,
            bound=bound,
            message=f"{backend}: {prob.status}",
        )
