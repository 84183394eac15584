"""The one adapter from a solver's settings to an engine of this package.

The mission planners (DE, PSO, BBO over priority keys and their memetic
variants) and the motion planners (DE, PSO, BBO over control points) run the
same engines. Each such solver's configuration holds its engine's
configuration whole, in a field ``engine``, beside the layer's own settings;
the engine's settings may also be given flat, as a user writes them::

    DESolver(pop_size=40, cr=0.3)            # lands in config.engine
    DEMotion(iterations=20, warm_spread=0.05)

A solver class names its engine (:attr:`EngineSolver.engine_config`) and the
layer's defaults for it (:attr:`EngineSolver.engine_defaults`: the book's
mission and motion settings differ, e.g. DE's crossover rate 0.2 against
0.4); whatever the defaults leave out is the engine's own default.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar

from armpa_opt.core.errors import ConfigError
from armpa_opt.optim.base import EngineConfig
from armpa_opt.optim.de import DEConfig


class EngineSolver:
    """Mixin of a solver that runs an engine; put it before the layer's solver base.

    The layer's configuration class must have a field ``engine`` holding an
    :class:`~armpa_opt.optim.base.EngineConfig`.
    """

    engine_config: ClassVar[type[EngineConfig]] = DEConfig
    """The engine's configuration class."""
    engine_defaults: ClassVar[Mapping[str, Any]] = {}
    """The layer's defaults of the engine's settings (the rest: the engine's own)."""

    @classmethod
    def engine_fields(cls) -> set[str]:
        """Names of the engine's settings (``pop_size``, ``iterations``, ...)."""
        return {f.name for f in dataclasses.fields(cls.engine_config)}

    @classmethod
    def default_engine(cls) -> EngineConfig:
        """The engine configuration with this solver's defaults."""
        return cls.engine_config(**cls.engine_defaults)

    @classmethod
    def setting_names(cls) -> set[str]:
        """The solver's settings and its engine's."""
        return super().setting_names() | cls.engine_fields()  # type: ignore[misc]

    def __init__(self, config: Any = None, **overrides: Any):
        engine_fields = self.engine_fields()
        engine = {k: overrides.pop(k) for k in list(overrides) if k in engine_fields}
        base = config if config is not None else self.Config(  # type: ignore[attr-defined]
            engine=self.default_engine())
        if not isinstance(base.engine, self.engine_config):
            raise ConfigError("engine", f"{self.name!r} needs a "  # type: ignore[attr-defined]
                              f"{self.engine_config.__name__}, got "
                              f"{type(base.engine).__name__}")
        if engine:
            try:
                base = dataclasses.replace(base, engine=dataclasses.replace(base.engine, **engine))
            except TypeError as exc:
                raise ConfigError("engine", str(exc)) from None
        super().__init__(base, **overrides)  # type: ignore[call-arg]


__all__ = ["EngineSolver"]
