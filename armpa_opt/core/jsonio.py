"""The one JSON encoding of the toolkit: NaN and infinities become ``null``.

Every ``--json`` output, saved result and store row goes through
:func:`to_jsonable`, so a reader never meets ``NaN`` (which is not JSON).
"""

from __future__ import annotations

import enum
import json
import math
import sys
from pathlib import Path
from types import MappingProxyType
from typing import Any


def to_jsonable(obj: Any) -> Any:
    """``obj`` as plain JSON types (numpy scalars and arrays, enums, paths included)."""
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, int):
        return obj
    if isinstance(obj, dict | MappingProxyType):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | set | frozenset):
        return [to_jsonable(v) for v in obj]
    np = sys.modules.get("numpy")  # a numpy value exists only if numpy is loaded
    if np is not None and isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if np is not None and isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, enum.Enum):
        return to_jsonable(obj.value)
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def dumps(obj: Any, *, indent: int | None = None) -> str:
    """Strict JSON text of ``obj`` (see :func:`to_jsonable`)."""
    return json.dumps(to_jsonable(obj), indent=indent, allow_nan=False)
