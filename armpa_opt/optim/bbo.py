"""Biogeography-based optimisation (5-11 ... 5-14).

Habitats are ranked by cost; the best holds ``S_max`` species, the worst none.
The rates follow (5-12): immigration ``lambda_S = I_r (1 - S / S_max)`` and
emigration ``mu_S = E_r S / S_max``, so the best habitat receives nothing and
the worst gives nothing. The book's "lambda = 1 - mu" is read on the
normalised curves: ``lambda_S / I_r = 1 - mu_S / E_r`` (exactly ``1 - mu`` when
``I_r = E_r = 1``, the motion setting). Each coordinate (SIV) of a habitat
immigrates with probability ``lambda_i`` from a source chosen by roulette on
``mu``. The species-count probabilities ``P_S`` are the steady state of the
birth-death chain (5-11), which exists because ``lambda_{S_max} = mu_0 = 0``;
the mutation rate (5-14) ``m_S = m_max (1 - P_S / P_max)``, ``P_max`` the
largest ``P_S``, spans ``[0, m_max]`` and is highest for improbable species
counts. A mutated coordinate takes a Gaussian step of ``mutation_scale`` times
the box width. The ``elites`` best habitats survive unchanged (elitism).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpa_opt.core.checks import check_range
from armpa_opt.core.errors import ConfigError
from armpa_opt.optim.base import Engine, EngineConfig


@dataclass(frozen=True, kw_only=True)
class BBOConfig(EngineConfig):
    """Book BBO settings (mission defaults: m_max = 0.5, E_r = mu = 0.2, I_r = 1).

    Attributes:
        m_max: Maximum mutation rate of (5-14).
        mu: Maximum emigration rate ``E_r`` of (5-12).
        immigration: Maximum immigration rate ``I_r`` of (5-12).
        elites: Number of best habitats kept unchanged each generation.
        mutation_scale: Standard deviation of a mutation step, as a fraction of the range.
    """

    m_max: float = 0.5
    mu: float = 0.2
    immigration: float = 1.0
    elites: int = 2
    mutation_scale: float = 0.02

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range(self, "m_max", 0.0, 1.0)
        check_range(self, "mu", 0.0, 1.0)
        check_range(self, "immigration", 0.0, 1.0)
        check_range(self, "mutation_scale", 0.0, 1.0)
        if self.mu == 0.0:
            raise ConfigError("mu", "must be > 0 (no habitat would ever emigrate)")
        if self.immigration == 0.0:
            raise ConfigError("immigration", "must be > 0 (no habitat would ever immigrate)")
        if not isinstance(self.elites, int) or not 0 <= self.elites < self.pop_size:
            raise ConfigError("elites", f"must be an integer in [0, {self.pop_size - 1}]")

    def build(self, lower, upper, rng, init=None) -> BBO:
        return BBO(self, lower, upper, rng, init)


def migration_rates(s_max: int, immigration: float, emigration: float):
    """(5-12) rates ``(lambda_S, mu_S)`` for species counts ``S = 0 .. s_max``."""
    s = np.arange(s_max + 1) / s_max
    return immigration * (1.0 - s), emigration * s


def species_probabilities(lam: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Steady state of the species-count chain (5-11) for rates indexed by S = 0..S_max.

    The chain is a birth-death process, so its steady state satisfies detailed
    balance ``P_{S+1} mu_{S+1} = P_S lambda_S``. It exists only if no
    probability leaks out of the ends (``lambda_{S_max} = mu_0 = 0``) and every
    inner rate is positive.

    Raises:
        ValueError: If the rates admit no steady state.
    """
    lam, mu = np.asarray(lam, dtype=float), np.asarray(mu, dtype=float)
    if lam[-1] != 0.0 or mu[0] != 0.0 or np.any(lam[:-1] <= 0) or np.any(mu[1:] <= 0):
        raise ValueError(
            "the chain (5-11) has a steady state only with lambda(S_max) = mu(0) = 0 "
            "and positive rates in between"
        )
    # log P_{S+1} - log P_S = log lambda_S - log mu_{S+1}
    log_p = np.concatenate([[0.0], np.cumsum(np.log(lam[:-1]) - np.log(mu[1:]))])
    p = np.exp(log_p - log_p.max())
    return p / p.sum()


def mutation_rates(p: np.ndarray, m_max: float) -> np.ndarray:
    """(5-14) ``m_S = m_max (1 - P_S / P_max)`` with ``P_max = max_S P_S``."""
    return m_max * (1.0 - p / p.max())


class BBO(Engine):
    """Running state of the book's BBO."""

    config: BBOConfig

    def _after_init(self) -> None:
        n, cfg = self.config.pop_size, self.config
        # species count by rank: rank 0 (best) has S_max = n - 1 species, the worst none
        species = np.arange(n - 1, -1, -1)
        lam_s, mu_s = migration_rates(n - 1, cfg.immigration, cfg.mu)  # (5-12)
        self.lam_rank, self.mu_rank = lam_s[species], mu_s[species]
        p = species_probabilities(lam_s, mu_s)  # (5-11) steady state
        self.mutation_rank = mutation_rates(p, cfg.m_max)[species]  # (5-14)

    def _propose(self) -> np.ndarray:
        cfg, rng = self.config, self.rng
        order = np.argsort(self.fitness, kind="stable")
        P = self.population[order]
        n, d = P.shape
        # migration: SIV j of habitat i immigrates with prob lambda_i from a mu-roulette source
        immigrate = rng.random((n, d)) < self.lam_rank[:, None]
        cdf = np.cumsum(self.mu_rank) / self.mu_rank.sum()
        src = np.minimum(np.searchsorted(cdf, rng.random((n, d))), n - 1)
        new = np.where(immigrate, P[src, np.arange(d)[None, :]], P)
        # mutation (5-14)
        mutate = rng.random((n, d)) < self.mutation_rank[:, None]
        step = rng.normal(0.0, cfg.mutation_scale, (n, d)) * (self.upper - self.lower)
        new = self.clip(np.where(mutate, new + step, new))
        self._elite_x = P[: cfg.elites].copy()
        self._elite_f = self.fitness[order][: cfg.elites].copy()
        return new

    def _select(self, X: np.ndarray, f: np.ndarray) -> None:
        # the migrated habitats replace the old ones; elites displace the worst
        pop, fit = X.copy(), f.copy()
        k = self.config.elites
        if k:
            worst = np.argsort(fit, kind="stable")[::-1][:k]
            pop[worst], fit[worst] = self._elite_x, self._elite_f
        self.population, self.fitness = pop, fit
