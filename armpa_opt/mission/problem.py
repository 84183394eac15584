"""The mission planning problem: a network, an objective, and the key-vector encoding.

:class:`MissionProblem` is what every mission solver receives. Metaheuristics
see it as a box-bounded minimisation over key vectors (:meth:`fitness` takes a
whole population); exact solvers read the network directly.

Objectives (SPEC 2.4):

* ``"orienteering"`` - maximise W_R subject to T_R <= T_nabla (tie-break: larger
  T_R); the objective reported is W_R (sense ``"max"``).
* ``"book"`` - minimise the mission cost C_R (5-5) subject to T_R <= T_nabla; the
  metaheuristics handle the budget through the penalty Lambda_R inside C_R.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.decode import KEY_HIGH, KEY_LOW, decode_batch, encode
from armpa_opt.mission.evaluate import (
    CostWeights,
    batch_metrics,
    orienteering_fitness,
)
from armpa_opt.mission.network import OperationNetwork

OBJECTIVES = ("orienteering", "book")
"""Names of the mission objectives."""

INFEASIBLE_OFFSET = 1e6
"""Added to C_R of routes over T_nabla in the metaheuristics' fitness (feasibility first)."""


@dataclass(frozen=True, eq=False)
class MissionProblem:
    """A mission planning instance.

    Known routes (e.g. the previous plan when re-planning) are not part of the
    problem: they go to ``Solver.solve(problem, warm_start=...)``, which refuses a
    route that is not valid in the network.

    Attributes:
        network: The operation network (carries S, D, T_nabla and the speed).
        objective: ``"orienteering"`` or ``"book"``.
        phi: Factors of the mission cost (5-5).
    """

    network: OperationNetwork
    objective: str = "orienteering"
    phi: CostWeights = field(default_factory=CostWeights)

    def __post_init__(self) -> None:
        if not isinstance(self.network, OperationNetwork):
            raise ConfigError("network", f"expected an OperationNetwork, got {self.network!r}")
        if self.objective not in OBJECTIVES:
            raise ConfigError(
                "objective", f"must be one of {', '.join(OBJECTIVES)}, got {self.objective!r}"
            )

    @property
    def sense(self) -> str:
        """``"max"`` for the orienteering objective (W_R), ``"min"`` for C_R."""
        return "max" if self.objective == "orienteering" else "min"

    @property
    def n_var(self) -> int:
        """Length of a key vector (one key per node)."""
        return self.network.n_nodes

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds of the keys."""
        return np.full(self.n_var, KEY_LOW)

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds of the keys."""
        return np.full(self.n_var, KEY_HIGH)

    def objective_value(self, metrics: dict) -> float:
        """The reported objective of a route's metrics: W_R or C_R."""
        return float(metrics["weight"] if self.objective == "orienteering" else metrics["cost"])

    def evaluate(self, X: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
        """Decode and measure a population.

        Returns:
            ``(metrics, routes, lengths)`` as from :func:`batch_metrics` and
            :func:`decode_batch`.
        """
        routes, lengths = decode_batch(self.network, X)
        return batch_metrics(self.network, routes, lengths, self.phi), routes, lengths

    def fitness(self, X: np.ndarray) -> np.ndarray:
        """Costs to minimise for a population of key vectors, ``(pop, k) -> (pop,)``."""
        m, _, _ = self.evaluate(X)
        if self.objective == "orienteering":
            return orienteering_fitness(m["route_time"], m["weight"], self.network.budget)
        # (5-5) mission cost with its built-in penalty Lambda_R; on top, any route within
        # T_nabla ranks before any route over it (the book's "big penalty" made strict:
        # a tiny overrun makes Lambda_R tiny too, and C_R alone would let it win)
        over = m["route_time"] > self.network.budget
        return np.where(over, INFEASIBLE_OFFSET + m["cost"], m["cost"])

    def initial_keys(self, n: int, rng: np.random.Generator, oversample: int = 4) -> np.ndarray:
        """``n`` key vectors that decode to routes within T_nabla where possible.

        Random keys are drawn and filtered to feasible routes; if too few survive,
        keys around the encoding of the fastest S-D route are perturbed with
        decreasing noise until ``n`` feasible ones are found. Rows are returned
        best-first by fitness only when feasible ones run out (then the fastest
        infeasible ones fill up).
        """
        net = self.network
        X = rng.uniform(KEY_LOW, KEY_HIGH, (oversample * n, self.n_var))
        m, _, _ = self.evaluate(X)
        ok = m["route_time"] <= net.budget
        pool = [X[ok]]
        have = int(ok.sum())
        if have < n:
            import networkx as nx

            fastest = nx.dijkstra_path(net.graph, net.start, net.end, weight="time")
            template = encode(net, fastest)
            for sigma in (60.0, 30.0, 15.0, 5.0):
                Y = np.clip(
                    template + rng.normal(0.0, sigma, (oversample * n, self.n_var)),
                    KEY_LOW,
                    KEY_HIGH,
                )
                mY, _, _ = self.evaluate(Y)
                okY = mY["route_time"] <= net.budget
                pool.append(Y[okY])
                have += int(okY.sum())
                if have >= n:
                    break
            if net.shortest_time() <= net.budget:
                pool.append(template[None, :])
        feas = np.vstack(pool)
        if len(feas) >= n:
            return feas[rng.permutation(len(feas))[:n]]
        # not enough feasible routes: fill with the least-overrunning random keys
        rest = X[~ok][np.argsort(m["route_time"][~ok])]
        return np.vstack([feas, rest])[:n]
