"""Markdown tables of a study page: numbers written the same way in every table."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["markdown_table"]


def _fmt(x: Any) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if isinstance(x, bool | np.bool_):
        return "yes" if x else "no"
    if isinstance(x, int | np.integer):
        return str(int(x))
    if isinstance(x, float | np.floating):
        a = abs(float(x))
        if a != 0 and (a >= 1e5 or a < 1e-3):
            return f"{float(x):.3g}"
        return f"{float(x):.4g}" if a < 100 else f"{float(x):.0f}"
    return str(x).replace("|", "\\|")  # a literal bar inside a Markdown table cell


def markdown_table(header: list[str], rows: list[list[Any]], align: list[str] | None = None
                   ) -> str:
    """A GitHub Markdown table (``align``: ``l`` or ``r`` per column)."""
    align = align or ["l"] + ["r"] * (len(header) - 1)
    out = ["| " + " | ".join(header) + " |",
           "|" + "|".join("---" if a == "l" else "---:" for a in align) + "|"]
    out += ["| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(out)
