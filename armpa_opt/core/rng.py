"""Seeding: one root seed in, independent generators out.

Every seed the toolkit takes is an integer in ``[0, 2**32)`` (:data:`SEED_LIMIT`,
checked by :func:`check_seed`), and every seed it derives is
``SeedSequence(root, spawn_key=key)`` read as one uint32 (:func:`derive_seed`): a
run, a replicate or a leg can be repeated alone from its root and key.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import TYPE_CHECKING

from armpa_opt.core.errors import ConfigError

if TYPE_CHECKING:  # numpy is imported where a generator is made, not to check a seed
    import numpy as np

SEED_LIMIT = 2**32
"""Seeds are integers in ``[0, SEED_LIMIT)`` (what a uint32 seed of numpy holds)."""


def check_seed(seed: object, field: str = "seed", *, optional: bool = False) -> int | None:
    """``seed`` if it is an integer in ``[0, 2**32)`` (or None when ``optional``).

    Raises:
        ConfigError: Naming ``field`` (e.g. ``--seed``) and the range.
    """
    if seed is None and optional:
        return None
    if (isinstance(seed, numbers.Integral) and not isinstance(seed, bool)
            and 0 <= seed < SEED_LIMIT):
        return int(seed)
    allowed = "an integer in [0, 2^32)" + (" or None" if optional else "")
    raise ConfigError(field, f"must be {allowed}, got {seed!r}")


def derive_seed(root: int | None, key: int | Sequence[int] = ()) -> int:
    """The 32-bit seed ``SeedSequence(root, spawn_key=key)`` (``key=()``: the root's own)."""
    import numpy as np

    spawn_key = (int(key),) if isinstance(key, numbers.Integral) else tuple(int(k) for k in key)
    ss = np.random.SeedSequence(root, spawn_key=spawn_key)
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def as_generator(
    seed: int | np.random.Generator | np.random.SeedSequence | None,
) -> np.random.Generator:
    """Return a generator for ``seed`` (an existing generator is passed through)."""
    import numpy as np

    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def spawn_seeds(root: int | None, n: int) -> list[int]:
    """Derive ``n`` independent integer seeds from ``root`` (``SeedSequence.spawn``).

    Run ``i`` can be repeated alone with ``spawn_seeds(root, n)[i]``. The children of
    ``spawn`` are the keys ``(0,) … (n-1,)``, so this is ``derive_seed(root, i)``.
    """
    import numpy as np

    children = np.random.SeedSequence(root).spawn(n)
    return [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]
