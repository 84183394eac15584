"""Network file formats: the toolkit's JSON and the orienteering text format.

JSON (written by :func:`save_network`)::

    {"nodes": [[x, y, z], ...],
     "edges": [{"u": 0, "v": 1}, {"u": 1, "v": 2,
                "task": {"priority": 5.0, "risk": 40.0, "duration": 90.0}}, ...],
     "start": 0, "end": 7, "budget": 34200.0, "speed": 2.5,
     "scores": [0, ...], "neutral_weight": 1.0, "risk_floor": 0.01}

``scores``, ``neutral_weight`` and ``risk_floor`` are optional; so is an edge's
``time`` (explicit travel times, given for every edge or none). Lengths, times
and weights are otherwise recomputed from the coordinates and tasks. ``start``
equal to ``end`` asks for depot tours.

Orienteering text (Tsiligirides 1984, Chao et al. 1996; SPEC 2.5): a first line
``Tmax P`` and one ``x y score`` line per point. The instance becomes a complete
graph with the scores on the nodes, Euclidean distances as edge times (speed 1),
neutral edge weight 0 and the budget ``Tmax``.

Built-in benchmark sets (Tsiligirides 1-3, Chao diamond and square) ship as
package data; :func:`builtin_orienteering` resolves one by name and
:func:`builtin_optima` gives its known optimal scores by budget.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.core.io import read_json, read_text
from armpa_opt.mission.network import OperationNetwork, Task

ENDPOINTS = {"first-last": (0, -1), "first-second": (0, 1)}
"""Start/end conventions: Tsiligirides sets use first/last, Chao sets first/second."""

_BUILTIN = Path(__file__).parent / "data" / "orienteering"


def network_to_dict(network: OperationNetwork) -> dict:
    """The JSON-ready description of a network."""
    edges = []
    times = network.edge_times
    for i, ((u, v), task) in enumerate(zip(network.edges.tolist(), network.tasks, strict=True)):
        e: dict = {"u": u, "v": v}
        if times is not None:
            e["time"] = float(times[i])
        if task is not None:
            e["task"] = {"priority": task.priority, "risk": task.risk, "duration": task.duration}
        edges.append(e)
    out = {
        "nodes": network.positions.tolist(),
        "edges": edges,
        "start": network.start,
        "end": network.end,
        "budget": network.budget,
        "speed": network.speed,
        "neutral_weight": network.neutral_weight,
        "risk_floor": network.risk_floor,
    }
    if np.any(network.scores > 0):
        out["scores"] = network.scores.tolist()
    return out


def network_from_dict(data: object, budget: float | None = None) -> OperationNetwork:
    """Build a network from its JSON description (see the module docstring).

    Args:
        data: The parsed JSON object.
        budget: Optional override of the file's budget.

    Raises:
        InputError: Naming the first missing or malformed field.
    """
    if not isinstance(data, dict):
        raise InputError("network: expected a JSON object with nodes, edges, start, end")
    for key in ("nodes", "edges", "start", "end"):
        if key not in data:
            raise InputError(f"network: missing field {key!r}")
    raw_edges = data["edges"]
    if not isinstance(raw_edges, list):
        raise InputError("edges: expected a list of {u, v[, task]} objects")
    pairs, tasks, times = [], [], []
    for i, e in enumerate(raw_edges):
        if not isinstance(e, dict) or "u" not in e or "v" not in e:
            raise InputError(f"edges[{i}]: expected an object with 'u' and 'v'")
        pairs.append((e["u"], e["v"]))
        times.append(e.get("time"))
        t = e.get("task")
        if t is None:
            tasks.append(None)
            continue
        if not isinstance(t, dict) or not {"priority", "risk", "duration"} <= set(t):
            raise InputError(f"edges[{i}].task: needs priority, risk and duration")
        try:
            tasks.append(Task(t["priority"], t["risk"], t["duration"]))
        except InputError as exc:
            raise InputError(f"edges[{i}].{exc}") from None
    kwargs = {}
    for key in ("speed", "neutral_weight", "risk_floor", "scores"):
        if key in data:
            kwargs[key] = data[key]
    given = [t is not None for t in times]
    if any(given):
        if not all(given):
            first = given.index(False)
            raise InputError(f"edges[{first}].time: missing (give every edge a time or none)")
        if not all(isinstance(t, int | float) and not isinstance(t, bool) for t in times):
            raise InputError("edges[].time: every edge time must be a number")
        kwargs["edge_times"] = times
    return OperationNetwork(
        data["nodes"],
        pairs,
        start=data["start"],
        end=data["end"],
        budget=data.get("budget", 3.42e4) if budget is None else budget,
        tasks=tasks,
        **kwargs,
    )


def save_network(network: OperationNetwork, path: str | Path) -> None:
    """Write a network as JSON."""
    Path(path).write_text(json.dumps(network_to_dict(network), indent=1) + "\n")


def load_network(path: str | Path, budget: float | None = None) -> OperationNetwork:
    """Read a network file (budget optionally overridden), by its name's ending.

    ``.oplib`` and ``.tsp``: a TSPLIB orienteering instance
    (:func:`armpa_opt.mission.tsplib.load_oplib`, a depot tour); anything else: the
    JSON written by :func:`save_network`.

    Raises:
        InputError: If the file is missing, not valid JSON or not a valid network
            (the message names the file and the field).
    """
    p = Path(path)
    from armpa_opt.mission.tsplib import SUFFIXES, load_oplib

    if p.suffix.lower() in SUFFIXES:
        return load_oplib(p, budget=budget)
    data = read_json(p)
    try:
        return network_from_dict(data, budget=budget)
    except InputError as exc:
        raise InputError(f"{p}: {exc}") from None


def parse_orienteering(
    text: str, *, budget: float | None = None, endpoints: str = "first-last", name: str = "input"
) -> OperationNetwork:
    """Parse an orienteering instance (see the module docstring).

    Args:
        text: File contents.
        budget: Override of ``Tmax`` (benchmark sets are run at several budgets).
        endpoints: ``"first-last"`` (Tsiligirides) or ``"first-second"`` (Chao).
        name: Used in error messages.

    Raises:
        InputError: For a malformed header or point line, fewer than 2 points, or a
            negative or non-finite score.
    """
    if endpoints not in ENDPOINTS:
        raise InputError(f"endpoints: must be one of {', '.join(ENDPOINTS)}, got {endpoints!r}")
    lines = [ln.split() for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise InputError(f"{name}: empty orienteering file")
    header = lines[0]
    try:
        tmax = float(header[0])
        if len(header) > 1:
            int(header[1])
    except (ValueError, IndexError):
        raise InputError(f"{name}: line 1 must be 'Tmax P', got {' '.join(header)!r}") from None
    pts = []
    for i, parts in enumerate(lines[1:], start=2):
        if len(parts) < 3:
            raise InputError(f"{name}: line {i} must be 'x y score', got {' '.join(parts)!r}")
        try:
            x, y, s = (float(v) for v in parts[:3])
        except ValueError:
            raise InputError(
                f"{name}: line {i} has a non-numeric value: {' '.join(parts)!r}"
            ) from None
        if not all(math.isfinite(v) for v in (x, y, s)):
            raise InputError(f"{name}: line {i} has a NaN or infinite value")
        if s < 0:
            raise InputError(f"{name}: line {i} has a negative score {s}")
        pts.append((x, y, s))
    if len(pts) < 2:
        raise InputError(f"{name}: needs at least two points (start and end)")
    arr = np.array(pts)
    k = len(arr)
    s_idx, d_idx = (i % k for i in ENDPOINTS[endpoints])
    iu, ju = np.triu_indices(k, 1)
    return OperationNetwork(
        np.column_stack([arr[:, :2], np.zeros(k)]),
        list(zip(iu.tolist(), ju.tolist(), strict=True)),
        start=s_idx,
        end=d_idx,
        budget=tmax if budget is None else budget,
        speed=1.0,
        scores=arr[:, 2],
        neutral_weight=0.0,
    )


def load_orienteering(
    path: str | Path, *, budget: float | None = None, endpoints: str | None = None
) -> OperationNetwork:
    """Read an orienteering file; endpoints default by name (``chao*`` first/second).

    Raises:
        InputError: For a missing, unreadable or malformed file (naming it).
    """
    p = Path(path)
    if endpoints is None:
        endpoints = "first-second" if p.name.lower().startswith("chao") else "first-last"
    text = read_text(p)
    return parse_orienteering(text, budget=budget, endpoints=endpoints, name=str(p))


def list_builtin_orienteering() -> list[str]:
    """Names of the built-in orienteering benchmark sets (file stems), sorted."""
    return sorted(p.stem for p in _BUILTIN.glob("*.txt"))


def builtin_orienteering(name: str) -> Path:
    """Path of a built-in orienteering set, e.g. ``"tsiligirides_1"`` or ``"chao_square_66"``.

    A trailing ``.txt`` is accepted.

    Raises:
        InputError: For an unknown name (the message lists the built-in names).
    """
    stem = str(name).removesuffix(".txt")
    path = _BUILTIN / f"{stem}.txt"
    if not path.is_file() or stem != Path(stem).name:
        known = ", ".join(list_builtin_orienteering())
        raise InputError(f"unknown built-in orienteering set {name!r}; built-in: {known}")
    return path


def builtin_optima(name: str) -> dict[float, float]:
    """Known optimal scores of a built-in set, budget -> score.

    Raises:
        InputError: For an unknown name.
    """
    stem = builtin_orienteering(name).stem
    table = json.loads((_BUILTIN / "optima.json").read_text())
    return {float(b): float(v) for b, v in table[stem].items()}
