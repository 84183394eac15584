"""A corpus of seeded networks whose time budget binds, with CP-SAT-proven optima.

On the book's networks T_nabla = 3.42e4 s rarely binds: the whole network
fits, and a heuristic's gap measured there says little. This corpus fixes
budgets relative to ``T_full``, the time of the best route when the budget is
unlimited (CP-SAT with a budget of 10^9 s): for each network, budgets of 25 %,
50 % and 75 % of ``T_full`` and the chapter-7 setting T_nabla = 14 400 s.

Networks are drawn with :func:`~armpa_opt.mission.generate.generate_network`
on open water (book defaults otherwise: 30 tasks, about three neighbours per
node). On the Whitsunday map the coast cuts the graph into clusters and the
same budgets leave little to choose (the book solvers' mean gap there was
below 1 %), so open water makes the harder and more telling corpus. S and D
are a seeded random pair instead of the farthest-apart one, so that a quarter
of ``T_full`` can still reach D. A network is kept only if its fastest S-D
route fits 25 % of ``T_full`` with a margin, the optimum of every budget beats
the fastest route (there is a choice to make) and CP-SAT proves every budget
optimal. The corpus file stores what regenerates each network (size, seed, S,
D), a fingerprint to detect a changed generator, and the proven optimum of
each budget. The corpus ships with the package (:data:`DEFAULT_CORPUS`) and is
rebuilt in place by::

    armpa mission corpus
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import networkx as nx
import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.core.result import Status
from armpa_opt.core.rng import spawn_seeds
from armpa_opt.mission.evaluate import route_metrics
from armpa_opt.mission.generate import generate_network
from armpa_opt.mission.network import OperationNetwork

FRACTIONS = (0.25, 0.5, 0.75)
"""Budgets as fractions of T_full."""

CH7_BUDGET = 14_400.0
"""The chapter-7 mission's available time T_nabla, seconds."""

UNLIMITED = 1e9
"""Budget standing in for T_nabla = infinity when T_full is measured."""

SIZES = (15, 20, 25, 30, 35, 40, 45, 50)
"""Network sizes of the default corpus (one network each, four budgets)."""

DEFAULT_ROOT = 9
"""Root seed of the default corpus."""

MARGIN = 1.25
"""The fastest S-D route must fit ``min(FRACTIONS) * T_full / MARGIN``."""

DEFAULT_CORPUS = Path(__file__).parent / "data" / "binding_corpus.json"

CORPORA = {
    "binding": DEFAULT_CORPUS,
    "fresh": Path(__file__).parent / "data" / "corpus_fresh.json",
    "holdout": Path(__file__).parent / "data" / "corpus_holdout.json",
    "whitsunday": Path(__file__).parent / "data" / "corpus_whitsunday.json",
    "unseen": Path(__file__).parent / "data" / "corpus_unseen.json",
    "sealed": Path(__file__).parent / "data" / "corpus_sealed.json",
    "blind": Path(__file__).parent / "data" / "corpus_blind.json",
    "untouched": Path(__file__).parent / "data" / "corpus_untouched.json",
}
"""Bundled corpora by name, 4 budgets on each network as in the binding corpus:
``binding`` (open water, 15-50 nodes: the corpus the memetic solvers were tuned
on), ``fresh`` (open water, root 777, 14-50 nodes: built to develop the closing
iterated local search, so looked at while it was written), ``holdout`` (open
water, root 9090, 14-50 nodes: run only after the solvers were fixed) and
``whitsunday`` (the book's map, root 4242, 14-50 nodes: run once, never tuned on)
``unseen`` (open water, root 271828, 14-50 nodes: built after ``holdout`` had
been looked at while the multi-start iterated local search was chosen, and run
only in the study; its worst cases were then looked at while the detour swap
was written) and ``sealed`` (open water, root 161803, 14-50 nodes: built before
the detour swap was written into the solvers, run once with seeds no study uses
to check it, and not tuned on) and ``blind`` (open water, root 577215, 14-50
nodes: built after the detour swap learnt to re-route windows, and run only in
the study) and ``untouched`` (open water, root 141421, 14-50 nodes: built after
the re-plans around a kept stretch were written and before their number of
draws was chosen on the other corpora, and run only in the study)."""


def corpus_path(name: str) -> Path:
    """File of a bundled corpus by name (see :data:`CORPORA`).

    Raises:
        InputError: For an unknown name.
    """
    if name not in CORPORA:
        raise InputError(f"corpus: unknown corpus {name!r}; bundled: {', '.join(CORPORA)}")
    return CORPORA[name]
"""The corpus file shipped with the package."""


def group_name(fraction: float | None) -> str:
    """Label of a budget group: ``"25%"``, ``"50%"``, ``"75%"`` or ``"T=14400"``."""
    return f"T={CH7_BUDGET:g}" if fraction is None else f"{100 * fraction:g}%"


GROUPS = tuple(group_name(f) for f in FRACTIONS) + (group_name(None),)
"""All group labels, in table order."""


@dataclass(frozen=True)
class CorpusInstance:
    """One network and budget of the corpus with its proven optimum.

    Attributes:
        name: Unique label, e.g. ``"k30-b50%"``.
        group: Budget group (see :data:`GROUPS`).
        n_nodes: Network size.
        seed: Generator seed.
        start: S.
        end: D.
        budget: T_nabla in seconds.
        t_full: Time of the best route with an unlimited budget.
        optimum: Proven optimal W_R.
        status: CP-SAT's status when the corpus was built (``"optimal"``).
        n_edges: Fingerprint: edges of the regenerated network.
        total_time: Fingerprint: sum of the edge times.
        map: The map the network was drawn on (see :data:`MAPS`).
    """

    name: str
    group: str
    n_nodes: int
    seed: int
    start: int
    end: int
    budget: float
    t_full: float
    optimum: float
    status: str
    n_edges: int
    total_time: float
    map: str = "open-water"

    def network(self) -> OperationNetwork:
        """Regenerate the network at this instance's budget.

        Raises:
            InputError: If the regenerated network differs from the fingerprint
                (the generator has changed since the corpus was built).
        """
        net = _base_network(self.n_nodes, self.seed, self.map).replace(
            start=self.start, end=self.end, budget=self.budget
        )
        if net.n_edges != self.n_edges or not math.isclose(
            float(net.times.sum()), self.total_time, rel_tol=1e-9
        ):
            raise InputError(
                f"corpus instance {self.name}: the generator no longer reproduces this "
                "network; rebuild the corpus (armpa mission corpus)"
            )
        return net


MAPS = ("open-water", "whitsunday")
"""Maps a corpus can be drawn on: open water, or the book's Whitsunday coast."""


def _base_network(n_nodes: int, seed: int, map_name: str = "open-water") -> OperationNetwork:
    from armpa_opt.world import GridMap

    if map_name == "whitsunday":
        from armpa_opt.mission.generate import default_mission_map

        return generate_network(default_mission_map(), n_nodes=n_nodes, seed=seed)
    return generate_network(GridMap.all_water(), n_nodes=n_nodes, seed=seed)


def load_corpus(path: str | Path = DEFAULT_CORPUS) -> list[CorpusInstance]:
    """Read a corpus file written by :func:`build_corpus` (default: the shipped one).

    Raises:
        InputError: If the file is not a corpus.
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text())
        out = []
        for net in data["networks"]:
            for inst in net["instances"]:
                out.append(
                    CorpusInstance(
                        name=f"k{net['n_nodes']}-b{inst['group']}",
                        group=inst["group"],
                        n_nodes=int(net["n_nodes"]),
                        seed=int(net["seed"]),
                        start=int(net["start"]),
                        end=int(net["end"]),
                        budget=float(inst["budget"]),
                        t_full=float(net["t_full"]),
                        optimum=float(inst["optimum"]),
                        status=str(inst["status"]),
                        n_edges=int(net["n_edges"]),
                        total_time=float(net["total_time"]),
                        map=str(net.get("map", "open-water")),
                    )
                )
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{p.name}: not a binding-budget corpus ({exc})") from None
    return out


def _prove(net: OperationNetwork, time_limit: float):
    from armpa_opt.mission.solvers import get_solver

    return get_solver("milp-cpsat").solve(net, time_limit=time_limit)


def build_network_entry(n_nodes: int, seed: int, time_limit: float,
                        map_name: str = "open-water", endpoints: str = "random"
                        ) -> dict[str, object] | None:
    """Corpus entry of one candidate network, or ``None`` if it is rejected.

    ``endpoints``: ``"random"`` (a seeded pair) or ``"farthest"`` (the generator's own
    S and D, the farthest-apart pair, as users' generated networks have them).
    """
    net = _base_network(n_nodes, seed, map_name)
    rng = np.random.default_rng(seed)
    if endpoints == "farthest":
        s, d = net.start, net.end
    else:
        s, d = (int(x) for x in rng.choice(n_nodes, size=2, replace=False))
    net = net.replace(start=s, end=d)
    full = _prove(net.replace(budget=UNLIMITED), time_limit)
    if full.status is not Status.OPTIMAL:
        return None
    t_full = float(full.metrics["route_time"])
    if net.shortest_time() * MARGIN > min(FRACTIONS) * t_full:
        return None
    fastest = nx.dijkstra_path(net.graph, s, d, weight="time")
    w_fastest = float(route_metrics(net, fastest)["weight"])
    instances = []
    for fraction in (*FRACTIONS, None):
        budget = CH7_BUDGET if fraction is None else fraction * t_full
        res = _prove(net.replace(budget=budget), time_limit)
        if res.status is not Status.OPTIMAL or res.objective <= w_fastest + 1e-9:
            return None  # unproven, or nothing to choose: the fastest route is optimal
        instances.append(
            {
                "group": group_name(fraction),
                "budget": budget,
                "optimum": float(res.objective),
                "status": res.status.value,
                "route_time": float(res.metrics["route_time"]),
                "cpsat_wall_time": round(res.stats.wall_time, 3),
            }
        )
    return {
        "n_nodes": n_nodes,
        "seed": seed,
        "map": map_name,
        "start": s,
        "end": d,
        "t_full": t_full,
        "n_edges": net.n_edges,
        "total_time": float(net.times.sum()),
        "instances": instances,
    }


def build_corpus(
    sizes: tuple[int, ...] = SIZES,
    root: int = DEFAULT_ROOT,
    time_limit: float = 60.0,
    max_candidates: int = 200,
    map_name: str = "open-water",
    endpoints: str = "random",
) -> dict[str, object]:
    """Draw one accepted network per size and prove every budget with CP-SAT.

    Candidate seeds come from ``spawn_seeds(root + n_nodes, max_candidates)``;
    the first accepted candidate is kept.

    Raises:
        InputError: If no candidate of a size is accepted.
    """
    networks = []
    for k in sizes:
        for seed in spawn_seeds(root + k, max_candidates):
            entry = build_network_entry(k, seed, time_limit, map_name, endpoints)
            if entry is not None:
                networks.append(entry)
                break
        else:
            raise InputError(f"no accepted {k}-node network in {max_candidates} candidates")
    return {
        "description": (
            "Binding-budget corpus: seeded networks on open water "
            "(generate_network defaults), S and D a seeded random pair, budgets at "
            "25/50/75 % of T_full (best route's time with an unlimited budget) and "
            f"T_nabla = {CH7_BUDGET:g} s; optima proven by milp-cpsat. Regenerate with "
            "armpa mission corpus"
        ),
        "root": root,
        "map": map_name,
        "endpoints": endpoints,
        "unlimited_budget": UNLIMITED,
        "networks": networks,
    }
