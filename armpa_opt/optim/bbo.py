"""Biogeography-based optimisation (5-11 ... 5-14).

Habitats are ranked by cost; the best holds ``S_max`` species, the worst none.
Emigration ``mu_S = E_r S / S_max`` and immigration ``lambda_S = 1 - mu_S``
(5-12, the book's ``lambda = 1 - mu``). Each coordinate (SIV) of a habitat
immigrates with probability ``lambda_i`` from a source chosen by roulette on
``mu``. The species-count probabilities ``P_S`` are the steady state of the
birth-death chain (5-11); the mutation rate (5-14)
``m_S = m_max (1 - P_S / P_max)`` is highest for improbable species counts.
A mutated coordinate takes a Gaussian step of ``mutation_scale`` times the box
width. The ``elites`` best habitats survive unchanged (elitism).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import null_space

from armpa_opt.core.errors import ConfigError
from armpa_opt.optim.base import Engine, EngineConfig, check_range


@dataclass(frozen=True, kw_only=True)
class BBOConfig(EngineConfig):
    """Book BBO settings (mission defaults: m_max = 0.5, E_r = mu = 0.2, lambda = 1 - mu).

    Attributes:
        m_max: Maximum mutation rate of (5-14).
        mu: Maximum emigration rate ``E_r`` of (5-12).
        elites: Number of best habitats kept unchanged each generation.
        mutation_scale: Standard deviation of a mutation step, as a fraction of the range.
    """

    m_max: float = 0.5
    mu: float = 0.2
    elites: int = 2
    mutation_scale: float = 0.02

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range(self, "m_max", 0.0, 1.0)
        check_range(self, "mu", 0.0, 1.0)
        check_range(self, "mutation_scale", 0.0, 1.0)
        if not isinstance(self.elites, int) or not 0 <= self.elites < self.pop_size:
            raise ConfigError("elites", f"must be an integer in [0, {self.pop_size - 1}]")

    def build(self, lower, upper, rng, init=None) -> BBO:
        return BBO(self, lower, upper, rng, init)


def species_probabilities(lam: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Steady state of the species-count chain (5-11) for rates indexed by S = 0..S_max."""
    s_max = len(lam) - 1
    A = np.zeros((s_max + 1, s_max + 1))
    for s in range(s_max + 1):
        A[s, s] = -(lam[s] + mu[s])
        if s > 0:
            A[s, s - 1] = lam[s - 1]
        if s < s_max:
            A[s, s + 1] = mu[s + 1]
    p = null_space(A)
    if p.shape[1] == 0:  # degenerate rates: fall back to a uniform distribution
        return np.full(s_max + 1, 1.0 / (s_max + 1))
    p = np.abs(p[:, 0])
    return p / p.sum()


class BBO(Engine):
    """Running state of the book's BBO."""

    config: BBOConfig

    def _after_init(self) -> None:
        n, cfg = self.config.pop_size, self.config
        # species count by rank: rank 0 (best) has S_max = n - 1 species
        species = np.arange(n - 1, -1, -1)
        self.mu_rank = cfg.mu * species / (n - 1)  # (5-12)
        self.lam_rank = 1.0 - self.mu_rank
        by_s_lam = 1.0 - cfg.mu * np.arange(n) / (n - 1)
        by_s_mu = cfg.mu * np.arange(n) / (n - 1)
        p = species_probabilities(by_s_lam, by_s_mu)[species]
        self.mutation_rank = cfg.m_max * (1.0 - p / p.max())  # (5-14)

    def _propose(self) -> np.ndarray:
        cfg, rng = self.config, self.rng
        order = np.argsort(self.fitness, kind="stable")
        P = self.population[order]
        n, d = P.shape
        # migration: SIV j of habitat i immigrates with prob lambda_i from a mu-roulette source
        immigrate = rng.random((n, d)) < self.lam_rank[:, None]
        if self.mu_rank.sum() > 0:
            cdf = np.cumsum(self.mu_rank) / self.mu_rank.sum()
            src = np.minimum(np.searchsorted(cdf, rng.random((n, d))), n - 1)
        else:
            src = np.broadcast_to(np.arange(n)[:, None], (n, d))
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
