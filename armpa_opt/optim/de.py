"""Differential evolution as the book describes it (5-6 ... 5-9).

Mutation adds a scaled difference of two random members to a *donor* that is
a random convex combination of the three picked members (5-7); the scale
factor is drawn per individual from ``[f_min, f_max]``. Binomial crossover
(5-8) takes the mutant's coordinate where ``rand <= cr`` and always at one
index ``k`` drawn once per generation. Selection (5-9) compares the parent
with the crossed offspring and, when ``mutant_selection`` is on (the book's
default: (5-9) selects over both the mutant and the trial), also with the
mutant itself, keeping the best of them. That costs two evaluations per
individual and generation; ``mutant_selection=False`` evaluates only the trial,
so DE spends the same number of evaluations as PSO and BBO.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpa_opt.core.checks import check_range
from armpa_opt.core.errors import ConfigError
from armpa_opt.optim.base import Engine, EngineConfig


@dataclass(frozen=True, kw_only=True)
class DEConfig(EngineConfig):
    """Book DE settings (mission layer defaults: pop 70, 100 iterations, F 0.2-0.8, CR 0.2).

    Attributes:
        f_min: Lower end of the scale factor ``F``.
        f_max: Upper end of the scale factor ``F``.
        cr: Crossover rate ``r_C`` of (5-8).
        mutant_selection: Also evaluate the mutant and let it compete in (5-9) (the
            book; ``2 * pop_size`` evaluations per generation). ``False`` evaluates
            only the trial (``pop_size`` per generation).
    """

    f_min: float = 0.2
    f_max: float = 0.8
    cr: float = 0.2
    mutant_selection: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range(self, "f_min", 0.0, 2.0)
        check_range(self, "f_max", 0.0, 2.0)
        check_range(self, "cr", 0.0, 1.0)
        if self.f_min > self.f_max:
            raise ConfigError("f_min", f"must be <= f_max ({self.f_max}), got {self.f_min}")

    @property
    def evaluations_per_generation(self) -> int:
        """Cost evaluations of one generation after the initial one."""
        return (2 if self.mutant_selection else 1) * self.pop_size

    def build(self, lower, upper, rng, init=None) -> DE:
        return DE(self, lower, upper, rng, init)


def three_others(keys: np.ndarray) -> np.ndarray:
    """Row ``i``'s three members ``(n, 3)``, all distinct and none ``i``, from random keys.

    ``keys`` ``(n, n - 1)`` ranks the other members of each row (it is overwritten): the
    three with the smallest keys, in increasing order of key, as the first three columns
    of ``argsort(keys)`` (three passes of ``argmin`` at a fraction of its cost), column
    ``c`` standing for member ``c`` below ``i`` and ``c + 1`` from ``i`` on.
    """
    n = keys.shape[0]
    rows = np.arange(n)
    r = np.empty((n, 3), dtype=np.intp)
    for c in range(3):
        r[:, c] = keys.argmin(axis=1)
        keys[rows, r[:, c]] = np.inf
    r += r >= rows[:, None]  # skip i itself
    return r


class DE(Engine):
    """Running state of the book's DE."""

    config: DEConfig

    def _propose(self) -> np.ndarray:
        cfg, P, rng = self.config, self.population, self.rng
        n, d = P.shape
        # three distinct members, all different from i (5-6)
        r = three_others(rng.random((n, n - 1)))
        x1, x2, x3 = P[r[:, 0]], P[r[:, 1]], P[r[:, 2]]
        # (5-7) donor: random convex combination of the triplet
        lam = rng.random((n, 3))
        lam /= lam.sum(axis=1, keepdims=True)
        donor = lam[:, :1] * x1 + lam[:, 1:2] * x2 + lam[:, 2:] * x3
        F = rng.uniform(cfg.f_min, cfg.f_max, size=(n, 1))
        mutant = self.clip(donor + F * (x1 - x2))
        # (5-8) binomial crossover, index k forced once per generation
        mask = rng.random((n, d)) <= cfg.cr
        mask[:, rng.integers(d)] = True
        trial = np.where(mask, mutant, P)
        return np.vstack([trial, mutant]) if cfg.mutant_selection else trial

    def _select(self, X: np.ndarray, f: np.ndarray) -> None:
        # (5-9) greedy one-to-one selection; ties favour the offspring
        n = len(self.population)
        cand = [(X[:n], f[:n])]
        if self.config.mutant_selection:
            cand.append((X[n:], f[n:]))
        for Xc, fc in cand:
            better = fc <= self.fitness
            self.population[better] = Xc[better]
            self.fitness[better] = fc[better]
