"""Seeding: one root seed in, independent generators out."""

from __future__ import annotations

import numpy as np


def as_generator(
    seed: int | np.random.Generator | np.random.SeedSequence | None,
) -> np.random.Generator:
    """Return a generator for ``seed`` (an existing generator is passed through)."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def spawn_seeds(root: int | None, n: int) -> list[int]:
    """Derive ``n`` independent integer seeds from ``root`` (``SeedSequence.spawn``).

    Run ``i`` can be repeated alone with ``spawn_seeds(root, n)[i]``.
    """
    children = np.random.SeedSequence(root).spawn(n)
    return [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]
