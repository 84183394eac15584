"""Memetic mission planners: the book's DE / PSO / BBO plus route improvement.

Not in the book. The book's algorithms stay as they are under ``de``, ``pso``
and ``bbo``; these variants (``de-ls``, ``pso-ls``, ``bbo-ls``) run the same
engine with the same settings and add, by default:

* at generation ``reroute_at`` (half-way with the book's 100 generations), the
  whole route re-planned by bidirectional labelling
  (:func:`armpa_opt.mission.reroute.best_path`, S to D within T_nabla, only
  routes heavier than the population's best), polished by the route local
  search (:func:`armpa_opt.mission.localsearch.improve`) and written back into
  the population as key vectors (Lamarckian learning:
  :func:`~armpa_opt.mission.decode.encode` gives keys that decode to exactly
  that route; they replace the worst members);
* at the end, the ``ls_final`` best distinct routes of the final population
  polished by the local search, and the best of them re-optimised window by
  window by labelling (:func:`~armpa_opt.mission.reroute.reoptimise_windows`)
  and polished again;
* then iterated local search (:meth:`_Improver.iterate`): first short walks
  (``ils_start_iterations`` kicks each) from the ``ls_final`` best routes so
  far, from ``ils_starts`` random-insertion routes
  (:func:`~armpa_opt.mission.localsearch.random_insertion`, drawn from the
  seed) and from ``ils_ratio_starts`` greedy-random ones
  (:func:`~armpa_opt.mission.localsearch.ratio_insertion`: Tsiligirides'
  score-over-time rule, which grows a route where value is dense; on the
  clustered OPLib pr264-gen1 polished random starts stay near 56 % of the best
  known score and ratio starts reach it), then a long walk (``ils_iterations``
  kicks, each cutting out at most ``ils_max_cut`` nodes) from the best route of
  all. On dense networks (mean degree above ``DENSE_DEGREE``: complete OPLib
  instances) a walk's kicks are of three kinds: the double bridge and segment cut
  (:func:`~armpa_opt.mission.localsearch.perturb`), an overfill (EA4OP's
  add-then-drop with a cluster of nodes, :func:`~armpa_opt.mission.localsearch.
  overfill`) and a scatter (nodes taken out anywhere, the route refilled with them
  barred, :func:`~armpa_opt.mission.localsearch.scatter`); on berlin52-gen1
  (unit scores) walks from a 36-node tour that is TSP-optimal for its nodes reach
  the optimum of 37 with them and never without. On sparse networks they found
  nothing the detour swap does not, at twice the CPU time (the
  ``memetic_generalisation`` corpora, paired), so their walks keep to the first
  kind. One walk from the best route stays in that route's basin (on OPLib's
  att48-gen3 every seed ended at 947 where 1 049 exists); the random starts
  put other basins within reach, and different seeds reach different ones.
  Between the short walks and the long one, the best distinct routes are
  recombined (:func:`~armpa_opt.mission.localsearch.recombine`, route-level
  crossover as in EA4OP: one route with the other's nodes inserted, cut back to
  T_nabla by the least weight lost per second saved), each child polished, in
  rounds while a child enters the ``recombine_elite`` best (at most
  ``recombine`` children): local optima of different basins hold different
  valuable regions, which no kick of a few nodes moves between (on OPLib's
  pr226-gen1 the short walks of two seeds ended 3-4 % below EA4OP, their
  children at its score). On dense networks
  ``ils_long_starts`` more long walks follow the one from the best route, each
  from a new random-insertion route: where the better tours differ from the
  population's in several regions at once, neither the kicks nor the children
  get there (OPLib's pr136-gen2, seed 3: every other stage ends at 97.0 % of
  EA4OP's score, a long random walk at 98.9 %), while a random start walked long
  enough sometimes does (short walks of the same starts are still far below the
  elite after 50 kicks, so the recombination never sees them). The best route
  found is reported;
* last, on sparse networks (mean degree up to ``DENSE_DEGREE``), detour swaps
  on that route (:func:`~armpa_opt.mission.reroute.swap_detours`): a light
  stretch given up (dropped, or re-routed onto a faster path) and its time
  spent on a heavy chain of unvisited nodes in place of a stretch of up to
  ``swap_spend`` edges elsewhere, found by labelling — the coupled two-segment
  change a kick does not make (``swap_drops`` give-ups tried, up to
  ``SWAP_ROUNDS`` rounds while they gain; off with ``swap_drops = 0`` or
  without labelling);
* and then, on sparse networks too, re-plans around a kept stretch
  (:func:`~armpa_opt.mission.reroute.replan_around`): a stretch of the route
  kept as it is or reversed and the ways to and from it re-planned by
  labelling, each heavier route polished and searched again until
  ``anchor_tries`` draws in a row bring nothing (off with ``anchor_tries = 0``
  or without labelling). A reversed stretch reaches a route that runs part of
  the network the other way round with a new way in and out, which no move
  keeping the stretch's direction makes.

Optionally (``ls_individuals > 0``) every ``ls_every`` generations the
``ls_individuals`` best distinct routes are improved by the local search and
written back too; off by default, since on the binding-budget corpus these
rounds cost more CPU than they gained once the labelling runs. Routes already
improved are not searched again (cached by route). Orienteering objective only
(routes are ranked by W_R, then T_R).
"""

from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from armpa_opt.core.checks import check_int, check_range
from armpa_opt.core.errors import ConfigError
from armpa_opt.mission.decode import decode_batch, encode, routes_from_batch
from armpa_opt.mission.evaluate import orienteering_fitness
from armpa_opt.mission.localsearch import (
    LocalSearchConfig,
    improve,
    overfill,
    perturb,
    random_insertion,
    ratio_insertion,
    recombine,
    route_value,
    scatter,
)
from armpa_opt.mission.problem import MissionProblem
from armpa_opt.mission.reroute import (
    RerouteConfig,
    best_path,
    reoptimise_windows,
    replan_around,
    swap_detours,
)
from armpa_opt.mission.solvers.base import REGISTRY
from armpa_opt.mission.solvers.metaheuristics import (
    BBOSolver,
    DESolver,
    MissionMetaheuristicConfig,
    PSOSolver,
)
from armpa_opt.optim import Engine, OptimResult

DENSE_DEGREE = 20
"""Mean node degree above which the local search keeps to its one-node moves."""
SWAP_ROUNDS = 4
"""Most rounds of detour swaps on the final route."""


@dataclass(frozen=True, kw_only=True)
class MemeticConfig(MissionMetaheuristicConfig):
    """Settings of a memetic planner (engine settings as for the book's solver).

    Attributes:
        local_search: Moves of the route local search.
        reroute: Cap of the labelling re-plans (``None``: no labelling).
        reroute_at: Generation of the whole-route re-plan (0 or past the last
            generation: at the end instead, not written back).
        ls_every: Generations between two rounds of local search.
        ls_individuals: Best distinct routes improved in each round (0: no rounds).
        ls_final: Best distinct routes of the final population polished at the end.
        ils_iterations: Kicks of the closing iterated local search from the best
            route (0: none).
        ils_strength: Largest share of the route's nodes one kick cuts out.
        ils_max_cut: Most nodes one kick cuts out, whatever the route's length (a
            fifth of a 115-node OPLib tour is 23 nodes, more than the polish
            refills: kroB200-gen1 ended 3.4 % below EA4OP on both tuning seeds,
            1.7 % and 0.8 % with the cap).
        ils_accept: Relative loss of W_R a kick may bring and still be walked from.
        ils_overfill: Share of the kicks on a dense network that add a cluster of
            up to ``ils_max_cut`` nodes whatever the budget and cut the route back
            to it (:func:`~armpa_opt.mission.localsearch.overfill`).
        ils_scatter: Share of the kicks on a dense network that take out up to
            ``ils_max_cut`` nodes from anywhere on the route and refill it with
            those nodes barred (:func:`~armpa_opt.mission.localsearch.scatter`).
            The other kicks (on a sparse network all, and those of the two kinds
            that cannot apply) are a double bridge and a segment cut
            (:func:`~armpa_opt.mission.localsearch.perturb`).
        ils_restart: Kicks after which the walk returns to the best route.
        ils_starts: Random-insertion routes from which short walks start besides
            the population's best routes (0: none; the long walk starts from the
            best route of all short walks).
        ils_ratio_starts: Greedy-random routes (:func:`~armpa_opt.mission.localsearch.
            ratio_insertion`, Tsiligirides' rule) from which short walks start too.
        ils_start_iterations: Kicks of each short walk.
        recombine: Most children of the best distinct routes after the short walks
            (:func:`~armpa_opt.mission.localsearch.recombine`: one route with the
            other's nodes, cut to the budget), each polished (0: none).
        recombine_elite: How many of the best distinct routes are paired in a round
            (rounds go on while a child enters them).
        ils_long_starts: Long walks (``ils_iterations`` kicks each) from new
            random-insertion routes after the one from the best route, on dense
            networks only (0: none; on sparse networks the detour swaps follow instead).
        swap_drops: Light stretches of the final route tried as the time for a new
            detour elsewhere (:func:`~armpa_opt.mission.reroute.swap_detours`; 0: none).
        swap_span: Most inner nodes of a dropped stretch (a re-routed window: two
            edges more).
        swap_spend: Most edges of the stretch a new detour replaces (1: one edge).
        anchor_tries: Re-plans around a kept stretch of the final route
            (:func:`~armpa_opt.mission.reroute.replan_around`) drawn in a row without
            gain before the search stops, on sparse networks with labelling (0: none).
    """

    local_search: LocalSearchConfig = field(default_factory=LocalSearchConfig)
    reroute: RerouteConfig | None = field(default_factory=RerouteConfig)
    reroute_at: int = 50
    ls_every: int = 10
    ls_individuals: int = 0
    ls_final: int = 3
    ils_iterations: int = 300
    ils_strength: float = 0.2
    ils_max_cut: int = 6
    ils_accept: float = 0.002
    ils_overfill: float = 0.5
    ils_scatter: float = 0.25
    ils_restart: int = 60
    ils_starts: int = 8
    ils_ratio_starts: int = 4
    ils_start_iterations: int = 50
    recombine: int = 60
    recombine_elite: int = 5
    ils_long_starts: int = 3
    swap_drops: int = 6
    swap_span: int = 4
    swap_spend: int = 2
    anchor_tries: int = 40

    def __post_init__(self) -> None:
        for name, lo in (("reroute_at", 0), ("ls_every", 1), ("ls_individuals", 0),
                         ("ls_final", 0), ("ils_iterations", 0), ("ils_restart", 1),
                         ("ils_starts", 0), ("ils_ratio_starts", 0), ("ils_start_iterations", 0),
                         ("swap_drops", 0), ("ils_max_cut", 1), ("recombine", 0),
                         ("recombine_elite", 2), ("ils_long_starts", 0),
                         ("swap_span", 1), ("swap_spend", 1), ("anchor_tries", 0)):
            check_int(self, name, lo)
        check_range(self, "ils_strength", 0.0, 1.0)
        check_range(self, "ils_accept", 0.0, 0.5)
        check_range(self, "ils_overfill", 0.0, 1.0)
        check_range(self, "ils_scatter", 0.0, 1.0)
        if self.ils_overfill + self.ils_scatter > 1.0 + 1e-12:
            raise ConfigError("ils_scatter", "ils_overfill + ils_scatter must be at most 1, got "
                                             f"{self.ils_overfill} + {self.ils_scatter}")


@dataclass
class _LearningState:
    """Counters of the route improvement over one run."""

    rounds: int = 0
    improved: int = 0
    moves: int = 0
    scans: int = 0
    reroutes: int = 0
    rerouted: int = 0
    windows: int = 0
    kicks: int = 0
    ils_improved: int = 0
    starts: int = 0
    children: int = 0
    swaps: int = 0
    anchors: int = 0
    anchored: int = 0


class _Improver:
    """Local search and labelling on one problem, each route searched once."""

    def __init__(self, problem: MissionProblem, cfg: MemeticConfig):
        self.problem, self.cfg = problem, cfg
        self.state = _LearningState()
        self._seen: dict[tuple[int, ...], tuple[int, ...]] = {}
        net = problem.network
        self.moves = cfg.local_search
        self.dense = net.n_edges > DENSE_DEGREE * net.n_nodes / 2
        if self.dense:
            # dense graphs (complete OPLib instances): re-routes through one node only;
            # two-node re-routes cost O(k^2) per segment and add little where every
            # pair of nodes is joined
            self.moves = dataclasses.replace(
                cfg.local_search, max_insert=min(cfg.local_search.max_insert, 1),
                path_insert=False)

    def polish(self, route: tuple[int, ...]) -> tuple[int, ...]:
        """Local optimum of ``route`` (cached)."""
        if route not in self._seen:
            res = improve(self.problem.network, route, self.moves)
            self.state.moves += res.moves
            self.state.scans += res.scans
            self.state.improved += res.moves > 0
            self._seen[route] = self._seen[res.route] = res.route
        return self._seen[route]

    def polish_all(self, routes: list[tuple[int, ...]]) -> list[tuple[int, ...]]:
        """Local optima of ``routes`` that differ from their start (duplicates removed)."""
        out: list[tuple[int, ...]] = []
        for r in routes:
            b = self.polish(r)
            if b != r and b not in out:
                out.append(b)
        return out

    def replan(self, best: tuple[int, ...]) -> tuple[int, ...] | None:
        """A heavier whole route than ``best`` by labelling, polished; ``None`` if not found."""
        net = self.problem.network
        if net.is_tour:
            return None  # the labelling joins two different ends
        w_best, _ = route_value(net, best)
        self.state.reroutes += 1
        found = best_path(
            net, net.start, net.end, net.budget, incumbent=w_best + 1e-9, config=self.cfg.reroute
        )
        if found.path is None or not _fits(net, found.path):
            return None
        self.state.rerouted += 1
        return self.polish(found.path)

    def iterate(self, start: tuple[int, ...], rng: np.random.Generator,
                deadline: float | None, kicks: int | None = None) -> tuple[int, ...]:
        """Iterated local search from ``start``: kick (:func:`perturb`), polish, accept.

        A polished kick is accepted when it is heavier, as heavy and faster, or at
        most ``ils_accept`` (relative) lighter; every ``ils_restart`` kicks the walk
        returns to the best route. The seed's generator draws the kicks, so
        different seeds walk into different basins. Stops after ``kicks``
        (default ``ils_iterations``) kicks or at ``deadline``.
        """
        cfg, net = self.cfg, self.problem.network
        best = cur = self.polish(start)
        wb, tb = route_value(net, best)
        wc, tc = wb, tb
        for it in range(cfg.ils_iterations if kicks is None else kicks):
            if deadline is not None and time.perf_counter() > deadline:
                break
            cand = self.kick(cur, rng)
            w, t = route_value(net, cand)
            self.state.kicks += 1
            if not t <= net.budget * (1 + 1e-12):
                continue
            if w > wc + 1e-9 or (w >= wc - 1e-9 and t < tc - 1e-9) or w >= wc * (
                1 - cfg.ils_accept
            ):
                cur, wc, tc = cand, w, t
            if w > wb + 1e-9 or (abs(w - wb) <= 1e-9 and t < tb - 1e-9):
                best, wb, tb = cand, w, t
                self.state.ils_improved += 1
            if (it + 1) % cfg.ils_restart == 0:
                cur, wc, tc = best, wb, tb
        return best

    def kick(self, route: tuple[int, ...], rng: np.random.Generator) -> tuple[int, ...]:
        """``route`` kicked and polished: an overfill, a scatter or a perturb kick.

        The kind is drawn with the shares ``ils_overfill`` and ``ils_scatter`` (the
        rest: :func:`perturb`) on a dense network; on a sparse one every kick is a
        perturb (no draw: the walks are those of the solver without the two kinds).
        A scatter kick's route is refilled with its removed nodes barred, then
        polished with every node allowed (which may bring them back where the new
        nodes left room). A kick that cannot apply (no node to add or to take out)
        is a perturb kick instead.
        """
        cfg, net = self.cfg, self.problem.network
        u = rng.random() if self.dense and (cfg.ils_overfill or cfg.ils_scatter) else 1.0
        if u < cfg.ils_overfill:
            child = overfill(net, route, rng, cfg.ils_max_cut)
            if child is not None:
                return self.polish(child)
        elif u < cfg.ils_overfill + cfg.ils_scatter:
            kicked, removed = scatter(net, route, rng, cfg.ils_max_cut)
            if removed:
                refilled = improve(net, kicked, self.moves, forbid=removed)
                self.state.moves += refilled.moves
                self.state.scans += refilled.scans
                return self.polish(refilled.route)
        return self.polish(perturb(net, route, rng, cfg.ils_strength, max_cut=cfg.ils_max_cut))

    def recombine(self, ranked: list[tuple[int, ...]], rng: np.random.Generator,
                  deadline: float | None) -> list[tuple[int, ...]]:
        """Polished children of the best distinct routes, round after round.

        Each round pairs the ``recombine_elite`` best routes known (``ranked``,
        best first, and the children so far), best pairs first and each pair both
        ways (``a`` with ``b``'s nodes, then ``b`` with ``a``'s); the rounds go on
        while a child enters that elite, until ``recombine`` children are made.
        """
        cfg, net = self.cfg, self.problem.network
        fitness = functools.partial(_route_fitness, self.problem)
        pool = list(ranked)
        out: list[tuple[int, ...]] = []
        made = 0
        while made < cfg.recombine:
            elite = pool[: cfg.recombine_elite]
            pairs = [(elite[i], elite[s]) for s in range(1, len(elite)) for i in range(s)]
            for x, y in pairs:
                for a, b in ((x, y), (y, x)):
                    if made >= cfg.recombine or (deadline is not None
                                                 and time.perf_counter() > deadline):
                        return out
                    child = recombine(net, a, b, rng)
                    made += 1
                    if child is not None and _fits(net, child):
                        self.state.children += 1
                        out.append(self.polish(child))
            pool = _distinct(sorted(pool + out, key=fitness))
            if pool[: cfg.recombine_elite] == elite:
                break  # no child entered the elite
        return out

    def swap(self, best: tuple[int, ...], deadline: float | None) -> tuple[int, ...]:
        """``best`` after detour swaps (:func:`swap_detours`) as long as they gain, polished."""
        cfg = self.cfg
        for _ in range(SWAP_ROUNDS):
            if deadline is not None and time.perf_counter() > deadline:
                break
            route, changed = swap_detours(self.problem.network, best, drops=cfg.swap_drops,
                                          max_drop=cfg.swap_span, spend=cfg.swap_spend,
                                          config=cfg.reroute)
            if not changed:
                break
            self.state.swaps += 1
            best = self.polish(route)
        return best

    def anchor(self, best: tuple[int, ...], rng: np.random.Generator,
               deadline: float | None) -> tuple[int, ...]:
        """``best`` after re-plans around kept stretches (:func:`replan_around`), polished.

        Each heavier route found is polished and searched again, until
        ``anchor_tries`` draws in a row bring nothing or ``deadline`` passes.
        """
        while deadline is None or time.perf_counter() <= deadline:
            route, draws = replan_around(self.problem.network, best, rng,
                                         tries=self.cfg.anchor_tries, config=self.cfg.reroute)
            self.state.anchors += draws
            if route == best:
                break
            self.state.anchored += 1
            best = self.polish(route)  # heavier within the budget; polishing only gains
        return best

    def windows(self, best: tuple[int, ...]) -> tuple[int, ...]:
        """``best`` re-optimised window by window by labelling, polished."""
        route, n = reoptimise_windows(self.problem.network, best, config=self.cfg.reroute)
        self.state.windows += n
        return self.polish(route) if n else best


class _Memetic:
    """Mixin replacing the plain engine run by the memetic one."""

    objectives: ClassVar[tuple[str, ...]] = ("orienteering",)
    Config = MemeticConfig
    config: MemeticConfig

    def _search(self, problem: MissionProblem, rng: np.random.Generator, init: np.ndarray | None,
                time_limit: float | None) -> tuple[OptimResult, list[int], dict[str, Any]]:
        cfg = self.config
        imp = _Improver(problem, cfg)
        fitness = functools.partial(_route_fitness, problem)

        def write_back(engine: Engine, routes: list[tuple[int, ...]]) -> None:
            if routes:
                keys = np.array([encode(problem.network, r, rng) for r in routes])
                engine.inject(keys, problem.fitness(keys))

        def learn(engine: Engine) -> None:
            it = engine.iteration
            if cfg.ls_individuals and it % cfg.ls_every == 0:
                routes = _best_routes(
                    problem, engine.population, engine.fitness, cfg.ls_individuals
                )
                write_back(engine, imp.polish_all(routes))
                imp.state.rounds += 1
            if cfg.reroute is not None and it == cfg.reroute_at:
                best = _best_routes(problem, engine.population, engine.fitness, 1)[0]
                found = imp.replan(best)
                write_back(engine, [found] if found is not None else [])

        started = time.perf_counter()
        deadline = None if time_limit is None else started + time_limit
        res = self._run_engine(problem, rng, init, time_limit, callback=learn)

        def late() -> bool:  # past the time limit: the remaining stages are skipped
            return deadline is not None and time.perf_counter() > deadline

        pool = _best_routes(problem, res.population, res.fitness, max(cfg.ls_final, 1))
        # the best route is polished even when late: the search repairs a route over budget
        candidates = pool + imp.polish_all(pool[: 1 if late() else cfg.ls_final])
        if cfg.reroute is not None and not late():
            if not imp.state.reroutes:  # the re-plan did not run during the search
                found = imp.replan(min(candidates, key=fitness))
                candidates += [found] if found is not None else []
            if not late():
                candidates.append(imp.windows(min(candidates, key=fitness)))
        if (cfg.ils_starts or cfg.ils_ratio_starts) and cfg.ils_start_iterations and not late():
            # short walks from the best routes so far and from random-insertion
            # routes: different basins, where one walk from the best stays in its own
            starts = _distinct(sorted(candidates, key=fitness))[: max(cfg.ls_final, 1)]
            starts += [random_insertion(problem.network, rng) for _ in range(cfg.ils_starts)]
            starts += [ratio_insertion(problem.network, rng) for _ in range(cfg.ils_ratio_starts)]
            for r in starts:
                if late():
                    break
                candidates.append(imp.iterate(r, rng, deadline, cfg.ils_start_iterations))
                imp.state.starts += 1
        if cfg.recombine and not late():
            candidates += imp.recombine(_distinct(sorted(candidates, key=fitness)), rng,
                                        deadline)
        if cfg.ils_iterations and not late():
            candidates.append(imp.iterate(min(candidates, key=fitness), rng, deadline))
            for _ in range(cfg.ils_long_starts if imp.dense else 0):
                # more long walks, from random-insertion routes: where the best
                # basin differs from the short walks' in several regions at once
                if late():
                    break
                candidates.append(imp.iterate(random_insertion(problem.network, rng), rng,
                                              deadline))
        route = min(candidates, key=fitness)
        if cfg.swap_drops and cfg.reroute is not None and not imp.dense and not late():
            route = min([route, imp.swap(route, deadline)], key=fitness)
        if cfg.anchor_tries and cfg.reroute is not None and not imp.dense and not late():
            route = imp.anchor(route, rng, deadline)
        extra = dataclasses.asdict(imp.state)
        return res, list(route), {f"ls_{k}": v for k, v in extra.items()}


def _best_routes(
    problem: MissionProblem, X: np.ndarray, f: np.ndarray, n: int
) -> list[tuple[int, ...]]:
    """The ``n`` best distinct decoded routes of a population."""
    order = np.argsort(f, kind="stable")
    routes = routes_from_batch(*decode_batch(problem.network, X[order]))
    out: list[tuple[int, ...]] = []
    for r in routes:
        if r not in out:
            out.append(r)
            if len(out) == n:
                break
    return out


def _distinct(routes: list[tuple[int, ...]]) -> list[tuple[int, ...]]:
    out: list[tuple[int, ...]] = []
    for r in routes:
        if r not in out:
            out.append(r)
    return out


def _fits(net, route: tuple[int, ...]) -> bool:
    return route_value(net, route)[1] <= net.budget * (1 + 1e-12)


def _route_fitness(problem: MissionProblem, route: tuple[int, ...]) -> float:
    net = problem.network
    w, t = route_value(net, route)
    return float(orienteering_fitness(np.array([t]), np.array([w]), net.budget)[0])


@REGISTRY.register("de-ls")
class DEMemetic(_Memetic, DESolver):
    """Memetic DE: the book's DE (5-6 ... 5-9) with a route local search."""


@REGISTRY.register("pso-ls")
class PSOMemetic(_Memetic, PSOSolver):
    """Memetic PSO: the book's PSO (5-10) with a route local search."""


@REGISTRY.register("bbo-ls")
class BBOMemetic(_Memetic, BBOSolver):
    """Memetic BBO: the book's BBO (5-11 ... 5-14) with a route local search."""
