"""Particle swarm optimisation (5-10) with the book's decreasing inertia.

Velocity: ``v = w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)``, position
``x += v``. Inertia: the book's ``w = (t_max - t) / t_max``, generalised to
``w = w_min + (w_max - w_min) (t_max - t) / t_max``. As in the book's loop
("for t = 1 to t_max"), ``t`` counts the velocity updates: the initial swarm is
evaluated before the loop, the first update uses ``t = 1`` and the last
``t = t_max``, where the inertia reaches ``w_min`` (0 in the book). ``t_max``
is the number of generations the run is given (``iterations``, or the horizon
:func:`~armpa_opt.optim.base.minimize` was called with). Velocities are
clamped to ``v_max_frac`` of the box width, and a particle leaving the box is
put back on its face with the offending velocity component reset (the book
states neither).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armpa_opt.core.checks import check_range
from armpa_opt.core.errors import ConfigError
from armpa_opt.optim.base import Engine, EngineConfig


@dataclass(frozen=True, kw_only=True)
class PSOConfig(EngineConfig):
    """Book PSO settings (mission defaults: c1 = 1.5, c2 = 2, inertia 1 -> 0).

    Attributes:
        c1: Cognitive acceleration (towards the particle's best).
        c2: Social acceleration (towards the swarm's best).
        w_max: Inertia at the first iteration.
        w_min: Inertia at the last iteration.
        v_max_frac: Velocity clamp as a fraction of each coordinate's range.
    """

    c1: float = 1.5
    c2: float = 2.0
    w_max: float = 1.0
    w_min: float = 0.0
    v_max_frac: float = 0.2

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("c1", "c2", "w_max", "w_min"):
            check_range(self, name, 0.0, 5.0)
        check_range(self, "v_max_frac", 1e-6, 1.0)
        if self.w_min > self.w_max:
            raise ConfigError("w_min", f"must be <= w_max ({self.w_max}), got {self.w_min}")

    def build(self, lower, upper, rng, init=None) -> PSO:
        return PSO(self, lower, upper, rng, init)


class PSO(Engine):
    """Running state of the swarm."""

    config: PSOConfig

    def _after_init(self) -> None:
        span = self.upper - self.lower
        self.v_max = self.config.v_max_frac * span
        self.velocity = self.rng.uniform(-self.v_max, self.v_max, size=self.population.shape)
        self.positions = self.population.copy()
        self.inertia_history: list[float] = []
        # self.population / self.fitness hold the personal bests

    def inertia(self) -> float:
        """Inertia weight of the coming velocity update ``t = iteration + 1``."""
        cfg = self.config
        t_max = max(self.horizon, 1)
        t = self.iteration + 1
        frac = max(t_max - t, 0) / t_max
        return cfg.w_min + (cfg.w_max - cfg.w_min) * frac

    def _propose(self) -> np.ndarray:
        cfg, rng, x = self.config, self.rng, self.positions
        gbest = self.population[np.argmin(self.fitness)]
        w = self.inertia()
        self.inertia_history.append(w)
        r1 = rng.random(x.shape)
        r2 = rng.random(x.shape)
        # (5-10) velocity and position update
        v = w * self.velocity + cfg.c1 * r1 * (self.population - x) + cfg.c2 * r2 * (gbest - x)
        v = np.clip(v, -self.v_max, self.v_max)
        x_new = x + v
        out = (x_new < self.lower) | (x_new > self.upper)
        v[out] = 0.0
        self.velocity = v
        self.positions = self.clip(x_new)
        return self.positions

    def _on_inject(self, i: int) -> None:
        # an injected personal best also moves its particle there, at rest
        self.positions[i] = self.population[i]
        self.velocity[i] = 0.0

    def _select(self, X: np.ndarray, f: np.ndarray) -> None:
        better = f <= self.fitness
        self.population[better] = X[better]
        self.fitness[better] = f[better]
