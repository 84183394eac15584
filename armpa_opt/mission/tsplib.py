"""TSPLIB / OPLib orienteering instances and EA4OP tour files (SPEC 6.4).

An OPLib instance (Kobeaga, Merino & Lozano's extension of Fischetti,
Salazar-González & Toth's benchmark) is a TSPLIB file of ``TYPE : OP`` with a
``COST_LIMIT`` and a ``NODE_SCORE_SECTION``. It becomes a complete graph whose
route is a **depot tour**; the distances are TSPLIB's own integer functions,
kept as explicit edge times (speed 1), so no float recomputation moves a
tour's length by a unit; node scores carry the profit, the depot's included.

The reader is this module's own: the ``tsplib95`` package (last released
2020) knows neither ``COST_LIMIT`` nor ``NODE_SCORE_SECTION``. Supported:

* specification lines ``KEY : value`` with any spacing around the colon
  (``KEY: value``, ``KEY :value``), keywords in any order, ``COMMENT`` lines;
* ``EDGE_WEIGHT_TYPE`` ``EUC_2D``, ``EUC_3D``, ``MAN_2D``, ``MAX_2D``,
  ``CEIL_2D``, ``ATT``, ``GEO`` (TSPLIB 95 definitions) and ``EXPLICIT`` with
  every ``EDGE_WEIGHT_FORMAT`` (``FULL_MATRIX``, ``UPPER_ROW``, ``LOWER_ROW``,
  ``UPPER_DIAG_ROW``, ``LOWER_DIAG_ROW`` and the four ``..._COL`` forms);
* sections ``NODE_COORD_SECTION``, ``NODE_SCORE_SECTION``, ``DEPOT_SECTION``
  (ended by ``-1``), ``EDGE_WEIGHT_SECTION``, ``DISPLAY_DATA_SECTION``; an
  optional ``EOF``.

A ``.sol`` file as OPLib's EA4OP solutions are written (``ROUTE_NODES``,
``ROUTE_SCORE``, ``ROUTE_COST``, ``NODE_SEQUENCE_SECTION``) is read by
:func:`read_tour`; :func:`check_tour` recomputes its score and cost on the
instance.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armpa_opt.core.errors import InputError
from armpa_opt.core.io import read_text
from armpa_opt.mission.network import OperationNetwork

DISTANCES = ("EUC_2D", "EUC_3D", "MAN_2D", "MAX_2D", "CEIL_2D", "ATT", "GEO", "EXPLICIT")
"""Edge weight types the reader computes."""

FORMATS = (
    "FULL_MATRIX", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW", "LOWER_DIAG_ROW",
    "UPPER_COL", "LOWER_COL", "UPPER_DIAG_COL", "LOWER_DIAG_COL",
)
"""``EDGE_WEIGHT_FORMAT`` values of explicit instances."""

_KEYWORDS = {
    "NAME", "TYPE", "COMMENT", "DIMENSION", "COST_LIMIT", "EDGE_WEIGHT_TYPE",
    "EDGE_WEIGHT_FORMAT", "NODE_COORD_TYPE", "DISPLAY_DATA_TYPE", "TSPSOL", "TSP_SOLUTION",
    "ROUTE_NODES", "ROUTE_SCORE", "ROUTE_COST", "CAPACITY", "EDGE_DATA_FORMAT",
}
_SECTIONS = {
    "NODE_COORD_SECTION", "NODE_SCORE_SECTION", "DEPOT_SECTION", "EDGE_WEIGHT_SECTION",
    "DISPLAY_DATA_SECTION", "NODE_SEQUENCE_SECTION",
}
_UNSUPPORTED_SECTIONS = {
    "FIXED_EDGES_SECTION", "EDGE_DATA_SECTION", "DEMAND_SECTION", "TOUR_SECTION",
}
SUFFIXES = (".oplib", ".tsp")
"""File name endings read as TSPLIB orienteering instances."""


@dataclass(frozen=True)
class TSPLIBInstance:
    """The contents of a TSPLIB orienteering file, node ids from 0.

    Attributes:
        name: ``NAME``.
        type: ``TYPE`` (``OP``, or ``TSP`` with a score section).
        dimension: Number of nodes.
        cost_limit: ``COST_LIMIT`` (the time budget), or ``None`` if absent.
        edge_weight_type: The distance function.
        distances: Symmetric integer-valued ``(n, n)`` distance matrix.
        scores: Node scores ``(n,)``.
        depot: The depot node (first of ``DEPOT_SECTION``; node 0 without one).
        coords: Coordinates for drawing ``(n, 2 or 3)``, or ``None``.
        comment: ``COMMENT`` lines joined.
    """

    name: str
    type: str
    dimension: int
    cost_limit: float | None
    edge_weight_type: str
    distances: np.ndarray = field(repr=False)
    scores: np.ndarray = field(repr=False)
    depot: int = 0
    coords: np.ndarray | None = field(default=None, repr=False)
    comment: str = ""

    def network(self, budget: float | None = None) -> OperationNetwork:
        """The instance as a depot-tour network (complete graph, explicit edge times).

        Args:
            budget: Override of ``COST_LIMIT`` (required when the file has none).

        Raises:
            InputError: Without a cost limit.
        """
        limit = self.cost_limit if budget is None else budget
        if limit is None:
            raise InputError(f"{self.name}: no COST_LIMIT in the file; give a budget")
        n = self.dimension
        iu, ju = np.triu_indices(n, 1)
        pos = np.zeros((n, 3))
        if self.coords is not None:
            pos[:, : min(self.coords.shape[1], 3)] = self.coords[:, :3]
            pos[:, 2] = 0.0  # depth is not a TSPLIB notion; coordinates are for drawing
        return OperationNetwork(
            pos,
            list(zip(iu.tolist(), ju.tolist(), strict=True)),
            start=self.depot,
            end=self.depot,
            budget=limit,
            speed=1.0,
            scores=self.scores,
            neutral_weight=0.0,
            edge_times=self.distances[iu, ju],
        )


@dataclass(frozen=True)
class TourFile:
    """A tour as OPLib's ``.sol`` files give one (node ids from 0).

    Attributes:
        name: ``NAME``.
        route: The closed tour, depot first and last.
        score: Declared ``ROUTE_SCORE`` (``None`` if absent).
        cost: Declared ``ROUTE_COST`` (``None`` if absent).
        cost_limit: Declared ``COST_LIMIT`` (``None`` if absent).
    """

    name: str
    route: tuple[int, ...]
    score: float | None
    cost: float | None
    cost_limit: float | None


@dataclass(frozen=True)
class TourCheck:
    """A tour measured on an instance.

    Attributes:
        score: Recomputed score (the depot's included).
        cost: Recomputed length with the instance's distances.
        feasible: Valid tour within the cost limit.
        problems: What makes it invalid (empty when valid).
    """

    score: float
    cost: float
    feasible: bool
    problems: tuple[str, ...]


# ---------------------------------------------------------------------- parsing
@dataclass
class _Parsed:
    spec: dict[str, str]
    sections: dict[str, list[str]]


def _split(text: str, name: str) -> _Parsed:
    """Specification keywords and the raw token lines of each section."""
    spec: dict[str, str] = {}
    sections: dict[str, list[str]] = {}
    current: list[str] | None = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        head = line.split(":", 1)[0].strip().upper() if ":" in line else line.split()[0].upper()
        if head == "EOF":
            break
        if head in _SECTIONS:
            current = sections.setdefault(head, [])
            rest = line.split(":", 1)[1].strip() if ":" in line else line[len(head):].strip()
            if rest:
                current.append(rest)
            continue
        if head in _UNSUPPORTED_SECTIONS:
            raise InputError(f"{name}: line {lineno}: section {head} is not supported")
        if ":" in line and head in _KEYWORDS:
            value = line.split(":", 1)[1].strip()
            if head == "COMMENT":
                spec[head] = f"{spec[head]} {value}".strip() if head in spec else value
            else:
                if head in spec:
                    raise InputError(f"{name}: line {lineno}: keyword {head} given twice")
                spec[head] = value
            current = None
            continue
        if current is None or head[:1].isalpha():
            if ":" in line or head[:1].isalpha():
                raise InputError(
                    f"{name}: line {lineno}: unknown keyword {head!r} "
                    f"(known: {', '.join(sorted(_KEYWORDS | _SECTIONS))})"
                )
            raise InputError(f"{name}: line {lineno}: data outside a section: {line!r}")
        current.append(line)
    return _Parsed(spec, sections)


def _numbers(lines: list[str], name: str, section: str) -> Iterator[float]:
    for line in lines:
        for tok in line.split():
            try:
                v = float(tok)
            except ValueError:
                raise InputError(f"{name}: {section}: {tok!r} is not a number") from None
            if not math.isfinite(v):
                raise InputError(f"{name}: {section}: {tok!r} is not finite")
            yield v


def _number_field(spec: dict[str, str], key: str, name: str) -> float | None:
    """The number a specification keyword gives, ``None`` if the keyword is absent.

    Args:
        spec: The specification part (keyword -> value text).
        key: The keyword.
        name: The instance's name, for messages.

    Raises:
        InputError: The value is not a number.
    """
    if key not in spec:
        return None
    try:
        return float(spec[key])
    except ValueError:
        raise InputError(f"{name}: {key}: expected a number, got {spec[key]!r}") from None


def _int_field(spec: dict[str, str], key: str, name: str) -> int | None:
    """A whole number >= 0 under ``key`` (``None`` if absent); see :func:`_number_field`."""
    v = _number_field(spec, key, name)
    if v is None:
        return None
    if v != int(v) or v < 0:
        raise InputError(f"{name}: {key}: expected a whole number >= 0, got {spec[key]!r}")
    return int(v)


def _float_field(spec: dict[str, str], key: str, name: str) -> float | None:
    """A finite number >= 0 under ``key`` (``None`` if absent); see :func:`_number_field`."""
    v = _number_field(spec, key, name)
    if v is not None and (not math.isfinite(v) or v < 0):
        raise InputError(f"{name}: {key}: expected a finite number >= 0, got {spec[key]!r}")
    return v


def _node_table(lines: list[str], n: int, width: int, name: str, section: str) -> np.ndarray:
    """Rows ``id v1 .. v_width`` for every node 1..n, as an ``(n, width)`` array."""
    out = np.full((n, width), np.nan)
    seen = np.zeros(n, dtype=bool)
    for line in lines:
        parts = line.split()
        if len(parts) != width + 1:
            raise InputError(
                f"{name}: {section}: expected 'id' and {width} value(s) per line, got {line!r}"
            )
        vals = list(_numbers([line], name, section))
        i = vals[0]
        if i != int(i) or not 1 <= i <= n:
            raise InputError(f"{name}: {section}: node id {parts[0]} is not in 1..{n}")
        i = int(i) - 1
        if seen[i]:
            raise InputError(f"{name}: {section}: node {i + 1} given twice")
        seen[i] = True
        out[i] = vals[1:]
    if not seen.all():
        missing = int(np.flatnonzero(~seen)[0]) + 1
        raise InputError(f"{name}: {section}: node {missing} is missing ({n} nodes expected)")
    return out


def parse_tsplib(text: str, *, name: str = "input") -> TSPLIBInstance:
    """Parse a TSPLIB orienteering instance (see the module docstring).

    Raises:
        InputError: Naming the file, the keyword or section and what is allowed.
    """
    p = _split(text, name)
    spec, sec = p.spec, p.sections
    kind = spec.get("TYPE", "").upper()
    if kind not in ("OP", "TSP"):
        raise InputError(f"{name}: TYPE: expected OP (or TSP with a NODE_SCORE_SECTION), "
                         f"got {spec.get('TYPE', 'nothing')!r}")
    n = _int_field(spec, "DIMENSION", name)
    if n is None or n < 3:
        raise InputError(f"{name}: DIMENSION: needs a whole number >= 3")
    if "NODE_SCORE_SECTION" not in sec:
        raise InputError(f"{name}: no NODE_SCORE_SECTION: not an orienteering instance")
    scores = _node_table(sec["NODE_SCORE_SECTION"], n, 1, name, "NODE_SCORE_SECTION")[:, 0]
    if np.any(scores < 0):
        raise InputError(f"{name}: NODE_SCORE_SECTION: scores must be >= 0")
    ewt = spec.get("EDGE_WEIGHT_TYPE", "").upper()
    if ewt not in DISTANCES:
        raise InputError(
            f"{name}: EDGE_WEIGHT_TYPE: expected one of {', '.join(DISTANCES)}, "
            f"got {spec.get('EDGE_WEIGHT_TYPE', 'nothing')!r}"
        )
    coords = None
    if "NODE_COORD_SECTION" in sec:
        three = ewt == "EUC_3D" or spec.get("NODE_COORD_TYPE", "").upper() == "THREED_COORDS"
        width = 3 if three else 2
        coords = _node_table(sec["NODE_COORD_SECTION"], n, width, name, "NODE_COORD_SECTION")
    elif "DISPLAY_DATA_SECTION" in sec:
        coords = _node_table(sec["DISPLAY_DATA_SECTION"], n, 2, name, "DISPLAY_DATA_SECTION")
    if ewt == "EXPLICIT":
        fmt = spec.get("EDGE_WEIGHT_FORMAT", "").upper()
        if fmt not in FORMATS:
            raise InputError(
                f"{name}: EDGE_WEIGHT_FORMAT: expected one of {', '.join(FORMATS)}, got "
                f"{spec.get('EDGE_WEIGHT_FORMAT', 'nothing')!r}"
            )
        if "EDGE_WEIGHT_SECTION" not in sec:
            raise InputError(f"{name}: EDGE_WEIGHT_TYPE EXPLICIT needs an EDGE_WEIGHT_SECTION")
        values = np.fromiter(_numbers(sec["EDGE_WEIGHT_SECTION"], name, "EDGE_WEIGHT_SECTION"),
                             dtype=float)
        dist = explicit_matrix(values, n, fmt, name)
    else:
        if coords is None or "NODE_COORD_SECTION" not in sec:
            raise InputError(f"{name}: EDGE_WEIGHT_TYPE {ewt} needs a NODE_COORD_SECTION")
        dist = distance_matrix(coords, ewt)
    if np.any(dist < 0):
        raise InputError(f"{name}: EDGE_WEIGHT_SECTION: distances must be >= 0")
    depot = 0
    if "DEPOT_SECTION" in sec:
        ids = [int(v) for v in _numbers(sec["DEPOT_SECTION"], name, "DEPOT_SECTION")]
        ids = ids[: ids.index(-1)] if -1 in ids else ids
        if not ids or not all(1 <= i <= n for i in ids):
            raise InputError(f"{name}: DEPOT_SECTION: expected a node id in 1..{n}, ended by -1")
        depot = ids[0] - 1
    return TSPLIBInstance(
        name=spec.get("NAME", name),
        type=kind,
        dimension=n,
        cost_limit=_float_field(spec, "COST_LIMIT", name),
        edge_weight_type=ewt,
        distances=dist,
        scores=scores,
        depot=depot,
        coords=coords,
        comment=spec.get("COMMENT", ""),
    )


def read_tsplib(path: str | Path) -> TSPLIBInstance:
    """Read a TSPLIB orienteering file (``.oplib`` or ``.tsp``)."""
    p = Path(path)
    return parse_tsplib(read_text(p), name=str(p))


def load_oplib(path: str | Path, budget: float | None = None) -> OperationNetwork:
    """The depot-tour network of a TSPLIB orienteering file (budget optionally overridden)."""
    return read_tsplib(path).network(budget)


# ---------------------------------------------------------------------- distances
def _nint(x: np.ndarray) -> np.ndarray:
    """TSPLIB's nint: ``(int)(x + 0.5)`` for x >= 0."""
    return np.floor(x + 0.5)


def distance_matrix(coords: np.ndarray, kind: str) -> np.ndarray:
    """TSPLIB 95 distances between all coordinate pairs, as a float matrix of integers.

    Args:
        coords: ``(n, 2)`` (``(n, 3)`` for ``EUC_3D``) coordinates.
        kind: An ``EDGE_WEIGHT_TYPE`` other than ``EXPLICIT``.
    """
    c = np.asarray(coords, dtype=float)
    if kind == "GEO":
        return _geo(c)
    d = c[:, None, :] - c[None, :, :]
    if kind in ("EUC_2D", "EUC_3D"):
        out = _nint(np.sqrt((d**2).sum(axis=2)))
    elif kind == "CEIL_2D":
        out = np.ceil(np.sqrt((d[..., :2] ** 2).sum(axis=2)) - 1e-12)
    elif kind == "MAN_2D":
        out = _nint(np.abs(d[..., :2]).sum(axis=2))
    elif kind == "MAX_2D":
        out = np.maximum(_nint(np.abs(d[..., 0])), _nint(np.abs(d[..., 1])))
    elif kind == "ATT":
        r = np.sqrt((d[..., :2] ** 2).sum(axis=2) / 10.0)
        t = _nint(r)
        out = np.where(t < r, t + 1, t)
    else:
        raise InputError(f"EDGE_WEIGHT_TYPE: cannot compute {kind!r} from coordinates")
    np.fill_diagonal(out, 0.0)
    return out


def _geo(c: np.ndarray) -> np.ndarray:
    """TSPLIB's GEO distance: DDD.MM degrees-minutes, an idealised sphere, truncated + 1."""
    pi = 3.141592
    deg = np.trunc(c)
    rad = pi * (deg + 5.0 * (c - deg) / 3.0) / 180.0
    lat, lon = rad[:, 0], rad[:, 1]
    q1 = np.cos(lon[:, None] - lon[None, :])
    q2 = np.cos(lat[:, None] - lat[None, :])
    q3 = np.cos(lat[:, None] + lat[None, :])
    arg = np.clip(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3), -1.0, 1.0)
    out = np.trunc(6378.388 * np.arccos(arg) + 1.0)
    np.fill_diagonal(out, 0.0)
    return out


def explicit_matrix(values: np.ndarray, n: int, fmt: str, name: str = "input") -> np.ndarray:
    """The symmetric matrix of an ``EDGE_WEIGHT_SECTION`` in format ``fmt``."""
    fmt = fmt.upper()
    if fmt == "FULL_MATRIX":
        if values.size != n * n:
            raise InputError(f"{name}: EDGE_WEIGHT_SECTION: FULL_MATRIX needs {n * n} values, "
                             f"got {values.size}")
        m = values.reshape(n, n)
        if not np.array_equal(m, m.T):
            raise InputError(f"{name}: EDGE_WEIGHT_SECTION: the matrix is not symmetric")
        return m.copy()
    diag = "DIAG" in fmt
    # a row-wise upper triangle is the column-wise lower one and vice versa
    upper = fmt.startswith("UPPER") == fmt.endswith("ROW")
    rows, cols = np.triu_indices(n, 0 if diag else 1) if upper else np.tril_indices(
        n, 0 if diag else -1)
    if values.size != rows.size:
        raise InputError(f"{name}: EDGE_WEIGHT_SECTION: {fmt} for {n} nodes needs "
                         f"{rows.size} values, got {values.size}")
    m = np.zeros((n, n))
    m[rows, cols] = values
    m[cols, rows] = values
    np.fill_diagonal(m, 0.0)
    return m


# ---------------------------------------------------------------------- tours
def parse_tour(text: str, *, name: str = "input") -> TourFile:
    """Parse an EA4OP ``.sol`` tour (the depot is listed once; the tour is closed here)."""
    p = _split(text, name)
    if "NODE_SEQUENCE_SECTION" not in p.sections:
        raise InputError(f"{name}: no NODE_SEQUENCE_SECTION: not a tour file")
    ids = [v for v in _numbers(p.sections["NODE_SEQUENCE_SECTION"], name,
                               "NODE_SEQUENCE_SECTION")]
    ids = ids[: ids.index(-1)] if -1 in ids else ids
    if not ids or any(v != int(v) or v < 1 for v in ids):
        raise InputError(f"{name}: NODE_SEQUENCE_SECTION: expected node ids >= 1, ended by -1")
    seq = [int(v) - 1 for v in ids]
    count = _int_field(p.spec, "ROUTE_NODES", name)
    if count is not None and count != len(seq):
        raise InputError(f"{name}: ROUTE_NODES is {count} but the sequence has {len(seq)} nodes")
    route = tuple(seq) if len(seq) == 1 else (*seq, seq[0])
    return TourFile(
        name=p.spec.get("NAME", name),
        route=route,
        score=_float_field(p.spec, "ROUTE_SCORE", name),
        cost=_float_field(p.spec, "ROUTE_COST", name),
        cost_limit=_float_field(p.spec, "COST_LIMIT", name),
    )


def read_tour(path: str | Path) -> TourFile:
    """Read an EA4OP ``.sol`` tour file."""
    p = Path(path)
    return parse_tour(read_text(p), name=str(p))


def check_tour(network: OperationNetwork, route: tuple[int, ...] | list[int]) -> TourCheck:
    """Score, length and validity of ``route`` on ``network`` (recomputed, nothing trusted)."""
    from armpa_opt.mission.evaluate import check_route, route_metrics

    r = [int(v) for v in route]
    if any(not 0 <= v < network.n_nodes for v in r):
        return TourCheck(math.nan, math.nan, False, ("node ids outside the instance",))
    m = route_metrics(network, r)
    problems = tuple(check_route(network, r))
    return TourCheck(float(m["weight"]), float(m["route_time"]), not problems, problems)


# ---------------------------------------------------------------------- bundled OPLib
_OPLIB = Path(__file__).parent / "data" / "oplib"
GENERATIONS = ("gen1", "gen2", "gen3")
"""OPLib generations bundled (instances with n <= 400)."""


def oplib_instances(generation: str | None = None) -> list[str]:
    """Names of the bundled OPLib instances (e.g. ``"eil51-gen1"``), smallest first."""
    gens = GENERATIONS if generation is None else (generation,)
    if generation is not None and generation not in GENERATIONS:
        raise InputError(f"generation: expected one of {', '.join(GENERATIONS)}, got "
                         f"{generation!r}")
    out = []
    for g in gens:
        for p in (_OPLIB / g).glob("*.oplib"):
            out.append(p.name.removesuffix("-50.oplib"))
    return sorted(out, key=lambda s: (oplib_size(s), s))


def oplib_size(name: str) -> int:
    """Nodes of a bundled instance, from its TSPLIB name (``kroA150-gen3`` -> 150)."""
    digits = "".join(ch for ch in str(name).split("-")[0] if ch.isdigit())
    return int(digits) if digits else 0


def oplib_path(name: str) -> Path:
    """File of a bundled OPLib instance, by name (``"kroA150-gen3"``; ``.oplib`` optional)."""
    stem = str(name).removesuffix(".oplib").removesuffix("-50")
    gen = stem.rsplit("-", 1)[-1]
    path = _OPLIB / gen / f"{stem}-50.oplib"
    if gen not in GENERATIONS or not path.is_file() or "/" in stem:
        known = oplib_instances()
        raise InputError(
            f"unknown OPLib instance {name!r}; bundled: {len(known)} instances of "
            f"{', '.join(GENERATIONS)} with n <= 400, e.g. {', '.join(known[:3])}"
        )
    return path


def oplib_reference(name: str) -> TourFile:
    """EA4OP's published tour of a bundled instance.

    Its declared score may be stale: recompute it with :func:`check_tour`, as OPLib
    later corrected the Gen3 scores of 8 instances.
    """
    path = oplib_path(name)
    return read_tour(_OPLIB / "ea4op" / path.parent.name / path.name.replace(".oplib", ".sol"))


__all__ = [
    "TSPLIBInstance", "TourCheck", "TourFile", "check_tour", "distance_matrix",
    "explicit_matrix", "load_oplib", "oplib_instances",
    "oplib_size", "oplib_path", "oplib_reference",
    "parse_tour", "parse_tsplib", "read_tour", "read_tsplib",
]
