"""Name-keyed registries of solvers (one per layer)."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Any, Generic, TypeVar

from armpa_opt.core.errors import ArmpaError, ConfigError

T = TypeVar("T")


class UnknownNameError(ArmpaError):
    """A name was looked up that no entry of the registry carries."""


class Registry(Generic[T]):
    """A mapping from names to classes that refuses duplicate names.

    Args:
        kind: What the registry holds, used in error messages (e.g. "mission solver").
    """

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        """Class decorator that adds the class under ``name`` and sets its ``name``.

        The name is written once, here; a class that already carries another
        name of its own (not inherited) is refused.
        """

        def decorator(obj: T) -> T:
            if name in self._entries:
                raise ValueError(f"{self.kind} {name!r} is already registered")
            own = vars(obj).get("name") if isinstance(obj, type) else None
            if own not in (None, "", name):
                raise ValueError(f"{self.kind} {obj!r} is named {own!r}, not {name!r}")
            if isinstance(obj, type):
                obj.name = name  # type: ignore[attr-defined]
            self._entries[name] = obj
            return obj

        return decorator

    def get(self, name: str) -> T:
        """Return the entry called ``name``; the error lists the known names."""
        try:
            return self._entries[name]
        except KeyError:
            known = ", ".join(sorted(self._entries))
            raise UnknownNameError(f"unknown {self.kind} {name!r}; registered: {known}") from None

    def build(self, name: object, settings: Mapping[str, Any] | None = None, *,
              where: str, name_field: str | None = None) -> Any:
        """The entry ``name`` built with ``settings``: how a settings table is checked.

        Building a solver validates its settings' names and values, so a file is
        refused when it is read, not when a run reaches the solver.

        Args:
            name: The registry name.
            settings: Keyword settings of the entry.
            where: Dotted field the settings sit under (``solvers.mission_options``);
                a bad setting is reported as ``where.SETTING``.
            name_field: The field that names the entry (default: ``where``).

        Raises:
            ConfigError: Naming the field of an unknown name or a refused setting.
        """
        if not isinstance(name, str) or name not in self._entries:
            raise ConfigError(name_field or where, f"unknown {self.kind} {name!r}; "
                              f"registered: {', '.join(sorted(self._entries))}")
        try:
            return self._entries[name](**dict(settings or {}))  # type: ignore[operator]
        except ConfigError as exc:
            raise ConfigError(f"{where}.{exc.field}",
                              str(exc).removeprefix(f"{exc.field}: ")) from None
        except TypeError as exc:
            # a value of a type the entry's own checks do not expect (e.g. a table)
            raise ConfigError(where, f"invalid settings ({exc})") from None

    def names(self, where: Callable[[T], bool] | None = None) -> list[str]:
        """Sorted names, optionally only those whose entry satisfies ``where``."""
        return sorted(n for n, e in self._entries.items() if where is None or where(e))

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._entries))

    def __len__(self) -> int:
        return len(self._entries)
