"""The operation network: waypoints, edges and the tasks placed on them (book 5.1).

An :class:`OperationNetwork` is an undirected, connected graph whose nodes are
3-D waypoints and whose edges may carry a task (5-1). Every edge has a length
(3-D Euclidean), a time ``t = d/|v| + delta`` and a weight (5-3); nodes may carry
a score (orienteering instances put their rewards on nodes). The value of a
route is the sum of the weights of its edges plus the scores of its nodes.

A network whose start and end are the same node (the depot) asks for a
**tour** (SPEC 6.4): a closed route ``(S, v1, ..., vk, S)`` with k >= 2 (no
edge twice, so no ``S-v-S``), or the empty tour ``(S,)``. The depot's score
counts once. Benchmark instances that define their own distances (TSPLIB's
rounded distance functions) give explicit ``edge_times``, which replace
``d/|v|``; the coordinates are then only for drawing.

Networks are immutable. :meth:`OperationNetwork.restrict` derives the network a
re-planning step needs (new start, remaining budget, traversed edges and
visited nodes removed) while keeping node ids stable.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property

import networkx as nx
import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.core.resources import shipped

_CH5 = shipped("mission_ch5")["network"]  # the book's chapter-5 network, written once

DEFAULT_SPEED = float(_CH5["speed"])
"""Water-referenced speed of the REMUS-100, m/s (SPEC 1.4; ``mission_ch5.toml``)."""

DEFAULT_BUDGET = float(_CH5["budget"])
"""Available mission time T_nabla of the book's chapter-5 experiments, seconds."""

RISK_FLOOR = float(_CH5["risk_floor"])
"""Smallest risk fraction used in w = rho / max(xi/100, floor) (SPEC 2.1)."""


@dataclass(frozen=True)
class Task:
    """A task placed on an edge (5-1).

    Attributes:
        priority: Priority rho (> 0; the generator draws U(1, 10)).
        risk: Absolute risk xi in percent, in [0, 100].
        duration: Completion time delta in seconds (>= 0).
    """

    priority: float
    risk: float
    duration: float

    def __post_init__(self) -> None:
        for name in ("priority", "risk", "duration"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise InputError(f"task {name}: must be a number, got {value!r}")
            if not math.isfinite(value):
                raise InputError(f"task {name}: must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.priority <= 0:
            raise InputError(f"task priority: must be > 0, got {self.priority}")
        if not 0.0 <= self.risk <= 100.0:
            raise InputError(f"task risk: must be a percentage in [0, 100], got {self.risk}")
        if self.duration < 0:
            raise InputError(f"task duration: must be >= 0 seconds, got {self.duration}")

    def weight(self, risk_floor: float = RISK_FLOOR) -> float:
        """Edge weight of the task: ``rho / max(xi/100, floor)`` (5-3, SPEC 2.1)."""
        return self.priority / max(self.risk / 100.0, risk_floor)


class OperationNetwork:
    """An immutable operation network G = (P, E) with tasks (5-2, 5-3).

    Args:
        positions: Waypoints, shape ``(k, 3)`` (x east, y north, z depth down; metres).
        edges: Undirected edges as ``(u, v)`` node-id pairs (no loops, no duplicates).
        start: Start node S.
        end: Destination node D (equal to S for a depot tour).
        budget: Available time T_nabla in seconds.
        speed: Water-referenced vehicle speed |v| in m/s.
        tasks: One entry per edge (``None`` for edges without a task), aligned with
            ``edges``; or ``None`` for no tasks.
        scores: Optional per-node scores (>= 0), collected when a route visits the node.
        neutral_weight: Weight of an edge without a task (book: 1).
        risk_floor: Smallest risk fraction in the task weight.
        edge_times: Optional travel time of each edge (aligned with ``edges``, >= 0),
            replacing ``length / speed``; task durations are still added.

    Raises:
        InputError: If any field is malformed, or S and D are not connected.
    """

    def __init__(
        self,
        positions: object,
        edges: Iterable[Sequence[int]],
        *,
        start: int,
        end: int,
        budget: float = DEFAULT_BUDGET,
        speed: float = DEFAULT_SPEED,
        tasks: Sequence[Task | None] | None = None,
        scores: object = None,
        neutral_weight: float = 1.0,
        risk_floor: float = RISK_FLOOR,
        edge_times: object = None,
    ):
        pos = _as_positions(positions)
        k = len(pos)
        edge_list = [tuple(e) for e in edges]
        if tasks is None:
            tasks = [None] * len(edge_list)
        tasks = list(tasks)
        if len(tasks) != len(edge_list):
            raise InputError(
                f"tasks: expected one entry per edge ({len(edge_list)}), got {len(tasks)}"
            )
        arr, order = _normalise_edges(edge_list, tasks, k)
        self._positions = _readonly(pos)
        self._edges = _readonly(arr)
        self._tasks: tuple[Task | None, ...] = tuple(tasks[i] for i in order)
        self._edge_times = None
        if edge_times is not None:
            try:
                et = np.asarray(edge_times, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise InputError("edge_times: expected one number per edge") from None
            if et.shape != (len(edge_list),):
                raise InputError(
                    f"edge_times: expected {len(edge_list)} values (one per edge), got {et.size}"
                )
            if not np.all(np.isfinite(et)) or np.any(et < 0):
                raise InputError("edge_times: every edge time must be a finite number >= 0")
            self._edge_times = _readonly(et[np.asarray(order, dtype=np.int64)])
        self.start = _node_id(start, k, "start")
        self.end = _node_id(end, k, "end")
        self.budget = _positive(budget, "budget")
        self.speed = _positive(speed, "speed")
        self.neutral_weight = _finite(neutral_weight, "neutral_weight")
        if self.neutral_weight < 0:
            raise InputError(f"neutral_weight: must be >= 0, got {self.neutral_weight}")
        self.risk_floor = _positive(risk_floor, "risk_floor")
        try:
            sc = np.zeros(k) if scores is None else np.asarray(scores, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"scores: expected {k} numbers, one per node") from None
        if sc.shape != (k,):
            raise InputError(f"scores: expected {k} values (one per node), got shape {sc.shape}")
        if not np.all(np.isfinite(sc)) or np.any(sc < 0):
            raise InputError("scores: every node score must be a finite number >= 0")
        self._scores = _readonly(sc)
        if not np.all(np.isfinite(self.times)):
            i = int(np.flatnonzero(~np.isfinite(self.times))[0])
            u, v = (int(x) for x in self._edges[i])
            raise InputError(
                f"edges: edge ({u}, {v}) has no finite travel time (length "
                f"{self.lengths[i]:.6g} m at speed {self.speed:.6g} m/s): coordinates or "
                "speed out of range")
        if not self.is_tour and not nx.has_path(self.graph, self.start, self.end):
            raise InputError(
                f"start {self.start} and end {self.end} are not connected in the network"
            )

    # ------------------------------------------------------------------ basic fields
    @property
    def positions(self) -> np.ndarray:
        """Waypoint coordinates, ``(k, 3)``, read-only."""
        return self._positions

    @property
    def edges(self) -> np.ndarray:
        """Edges as a read-only ``(m, 2)`` int array with ``u < v``, sorted."""
        return self._edges

    @property
    def tasks(self) -> tuple[Task | None, ...]:
        """Task of each edge (``None`` without a task), aligned with :attr:`edges`."""
        return self._tasks

    @property
    def scores(self) -> np.ndarray:
        """Per-node scores, ``(k,)``, read-only (zeros for the book's networks)."""
        return self._scores

    @property
    def is_tour(self) -> bool:
        """Whether routes are depot tours (S = D)."""
        return self.start == self.end

    @property
    def edge_times(self) -> np.ndarray | None:
        """Explicit travel times per edge (``None``: ``length / speed``)."""
        return self._edge_times

    @property
    def n_nodes(self) -> int:
        """Number of waypoints k (isolated nodes included)."""
        return len(self._positions)

    @property
    def n_edges(self) -> int:
        """Number of edges m."""
        return len(self._edges)

    @property
    def n_tasks(self) -> int:
        """Number of edges carrying a task."""
        return sum(t is not None for t in self._tasks)

    # ------------------------------------------------------------------ edge attributes
    @cached_property
    def lengths(self) -> np.ndarray:
        """3-D Euclidean edge lengths d (5-3), ``(m,)``."""
        p = self._positions
        return _readonly(np.linalg.norm(p[self._edges[:, 0]] - p[self._edges[:, 1]], axis=1))

    @cached_property
    def durations(self) -> np.ndarray:
        """Task duration delta per edge (0 without a task), ``(m,)``."""
        return _readonly(np.array([0.0 if t is None else t.duration for t in self._tasks]))

    @cached_property
    def times(self) -> np.ndarray:
        """Edge times t = d/|v| + delta (5-3), or the explicit times + delta, ``(m,)``."""
        travel = self.lengths / self.speed if self._edge_times is None else self._edge_times
        return _readonly(travel + self.durations)

    @cached_property
    def weights(self) -> np.ndarray:
        """Edge weights w (5-3 with SPEC 2.1's risk reading), ``(m,)``."""
        w = [self.neutral_weight if t is None else t.weight(self.risk_floor) for t in self._tasks]
        return _readonly(np.array(w, dtype=float))

    @cached_property
    def has_task(self) -> np.ndarray:
        """Boolean per edge: whether it carries a task."""
        return _readonly(np.array([t is not None for t in self._tasks], dtype=bool))

    # ------------------------------------------------------------------ dense views (hot path)
    @cached_property
    def adjacency(self) -> np.ndarray:
        """Symmetric boolean adjacency matrix, ``(k, k)``."""
        a = np.zeros((self.n_nodes, self.n_nodes), dtype=bool)
        u, v = self._edges.T
        a[u, v] = a[v, u] = True
        return _readonly(a)

    @cached_property
    def time_matrix(self) -> np.ndarray:
        """Edge times as a symmetric ``(k, k)`` matrix (``inf`` where there is no edge)."""
        return self._dense(self.times, np.inf)

    @cached_property
    def weight_matrix(self) -> np.ndarray:
        """Edge weights as a symmetric ``(k, k)`` matrix (0 where there is no edge)."""
        return self._dense(self.weights, 0.0)

    @cached_property
    def task_matrix(self) -> np.ndarray:
        """Boolean ``(k, k)`` matrix: the edge exists and carries a task."""
        a = np.zeros((self.n_nodes, self.n_nodes), dtype=bool)
        u, v = self._edges[self.has_task].T
        a[u, v] = a[v, u] = True
        return _readonly(a)

    @cached_property
    def edge_index(self) -> dict[tuple[int, int], int]:
        """Map from an ordered pair ``(u, v)`` (both orders) to the edge's row in :attr:`edges`."""
        out: dict[tuple[int, int], int] = {}
        for i, (u, v) in enumerate(self._edges.tolist()):
            out[(u, v)] = out[(v, u)] = i
        return out

    @cached_property
    def neighbours(self) -> tuple[np.ndarray, ...]:
        """Neighbour ids of each node (ascending)."""
        return tuple(np.flatnonzero(row) for row in self.adjacency)

    @cached_property
    def graph(self) -> nx.Graph:
        """The network as a networkx graph (edge attributes ``length``, ``time``, ``weight``).

        The graph is a fresh structure built once; treat it as read-only.
        """
        g = nx.Graph()
        g.add_nodes_from(range(self.n_nodes))
        for i, (u, v) in enumerate(self._edges.tolist()):
            g.add_edge(
                u,
                v,
                length=float(self.lengths[i]),
                time=float(self.times[i]),
                weight=float(self.weights[i]),
                task=self._tasks[i] is not None,
            )
        return g

    @cached_property
    def active_nodes(self) -> np.ndarray:
        """Ids of nodes with at least one edge, plus S and D."""
        deg = self.adjacency.any(axis=1)
        deg[[self.start, self.end]] = True
        return _readonly(np.flatnonzero(deg))

    def shortest_time(self) -> float:
        """Time of the fastest S-D route (Dijkstra on edge times; 0 for a tour)."""
        if self.is_tour:
            return 0.0  # the empty tour
        return float(nx.dijkstra_path_length(self.graph, self.start, self.end, weight="time"))

    def _dense(self, values: np.ndarray, fill: float) -> np.ndarray:
        m = np.full((self.n_nodes, self.n_nodes), fill)
        u, v = self._edges.T
        m[u, v] = m[v, u] = values
        return _readonly(m)

    # ------------------------------------------------------------------ derived networks
    def replace(self, **changes: object) -> OperationNetwork:
        """A copy with constructor fields replaced (``start``, ``end``, ``budget``, ...)."""
        fields = {
            "positions": self._positions,
            "edges": self._edges.tolist(),
            "start": self.start,
            "end": self.end,
            "budget": self.budget,
            "speed": self.speed,
            "tasks": self._tasks,
            "scores": self._scores,
            "neutral_weight": self.neutral_weight,
            "risk_floor": self.risk_floor,
            "edge_times": self._edge_times,
        }
        unknown = set(changes) - set(fields)
        if unknown:
            raise InputError(f"unknown network field(s): {', '.join(sorted(unknown))}")
        fields.update(changes)
        return OperationNetwork(**fields)  # type: ignore[arg-type]

    def restrict(
        self,
        *,
        start: int | None = None,
        budget: float | None = None,
        removed_edges: Iterable[Sequence[int]] = (),
        removed_nodes: Iterable[int] = (),
    ) -> OperationNetwork:
        """The network left for re-planning (book 7.2, SPEC 4 step 3).

        Node ids are kept: removed nodes stay as isolated waypoints, so routes of
        the restricted network use the same ids as the original one. Node scores
        of removed nodes and of a new start (collected on arrival) are cleared.

        Args:
            start: New start node (e.g. the waypoint just reached).
            budget: Remaining available time T_nabla in seconds.
            removed_edges: Edges to drop, as ``(u, v)`` pairs in either order.
            removed_nodes: Nodes to drop with all their edges (not the new start or the end).

        Raises:
            InputError: If a removed edge does not exist, a removed node is the start
                or the end, or the new start cannot reach the end.
        """
        new_start = self.start if start is None else _node_id(start, self.n_nodes, "start")
        drop_nodes = {_node_id(n, self.n_nodes, "removed_nodes") for n in removed_nodes}
        for n in (new_start, self.end):
            if n in drop_nodes:
                raise InputError(f"removed_nodes: cannot remove node {n}, the start or the end")
        drop_edges = set()
        for e in removed_edges:
            pair = tuple(int(x) for x in e)
            if len(pair) != 2 or pair not in self.edge_index:
                raise InputError(f"removed_edges: {tuple(e)} is not an edge of the network")
            drop_edges.add(self.edge_index[pair])
        keep = [
            i
            for i, (u, v) in enumerate(self._edges.tolist())
            if i not in drop_edges and u not in drop_nodes and v not in drop_nodes
        ]
        scores = self._scores.copy()
        scores[list(drop_nodes)] = 0.0
        if new_start != self.start:
            scores[new_start] = 0.0  # collected on arrival at the new start
            if self.is_tour:
                scores[self.end] = 0.0  # the depot's score was collected on departure
        return self.replace(
            edges=self._edges[keep].tolist(),
            tasks=[self._tasks[i] for i in keep],
            edge_times=None if self._edge_times is None else self._edge_times[keep],
            start=new_start,
            budget=self.budget if budget is None else budget,
            scores=scores,
        )

    def __repr__(self) -> str:
        if self.is_tour:
            return (
                f"OperationNetwork(k={self.n_nodes}, m={self.n_edges}, tasks={self.n_tasks}, "
                f"depot={self.start}, budget={self.budget:g} s)"
            )
        return (
            f"OperationNetwork(k={self.n_nodes}, m={self.n_edges}, tasks={self.n_tasks}, "
            f"S={self.start}, D={self.end}, budget={self.budget:g} s)"
        )


# ---------------------------------------------------------------------- validation helpers
def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _as_positions(positions: object) -> np.ndarray:
    try:
        pos = np.array(positions, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"nodes: not a numeric array of coordinates ({exc})") from None
    if pos.ndim != 2 or pos.shape[1] not in (2, 3) or len(pos) < 2:
        raise InputError(f"nodes: expected at least 2 rows of [x, y, z], got shape {pos.shape}")
    if pos.shape[1] == 2:
        pos = np.hstack([pos, np.zeros((len(pos), 1))])
    if not np.all(np.isfinite(pos)):
        bad = int(np.flatnonzero(~np.isfinite(pos).all(axis=1))[0])
        raise InputError(f"nodes: node {bad} has a NaN or infinite coordinate")
    if np.any(pos[:, 2] < 0):
        bad = int(np.flatnonzero(pos[:, 2] < 0)[0])
        raise InputError(f"nodes: node {bad} has a negative depth z = {pos[bad, 2]} (z >= 0)")
    return pos


def _node_id(value: object, k: int, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(f"{name}: node ids are integers, got {value!r}")
    if not 0 <= int(value) < k:
        raise InputError(f"{name}: node {value} is not in the network (ids 0..{k - 1})")
    return int(value)


def _finite(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise InputError(f"{name}: must be a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise InputError(f"{name}: must be finite, got {value!r}")
    return float(value)


def _positive(value: object, name: str) -> float:
    v = _finite(value, name)
    if v <= 0:
        raise InputError(f"{name}: must be > 0, got {v}")
    return v


def _normalise_edges(
    edges: list[tuple], tasks: list[Task | None], k: int
) -> tuple[np.ndarray, list[int]]:
    """Edges as a sorted ``(m, 2)`` array with ``u < v``, and the input row of each."""
    seen: dict[tuple[int, int], int] = {}
    for i, (e, task) in enumerate(zip(edges, tasks, strict=True)):
        if len(e) != 2:
            raise InputError(f"edges[{i}]: expected a pair (u, v), got {e!r}")
        u, v = (_node_id(x, k, f"edges[{i}]") for x in e)
        if u == v:
            raise InputError(f"edges[{i}]: self-loop at node {u}")
        key = (min(u, v), max(u, v))
        if key in seen:
            raise InputError(f"edges[{i}]: duplicate edge {key}")
        if task is not None and not isinstance(task, Task):
            raise InputError(f"edges[{i}]: task must be a Task or None, got {task!r}")
        seen[key] = i
    order = sorted(seen)
    arr = np.array(order, dtype=np.int64).reshape(-1, 2)
    return arr, [seen[key] for key in order]
