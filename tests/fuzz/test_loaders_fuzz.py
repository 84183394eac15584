"""Fuzzing every loader: any input either loads or raises the toolkit's own error.

Each loader gets raw inputs (arbitrary bytes and text, text built from the
format's own fragments) and structured ones (a valid document with a few
values replaced by wrong types, NaN/inf, negative or huge numbers, with keys
removed or added). Whatever the input, the loader returns a value or raises
:class:`ArmpaError`; an ``InputError`` about a file names that file.

The examples are derandomised (:func:`fuzz`) so that every run tries the same
inputs; ``conftest.py`` counts them and prints the total at the end of the run.
"""

from __future__ import annotations

import copy
import io
import json
import math
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armpa_opt.core.errors import ArmpaError, InputError

FORMULATIONS = Path(__file__).parents[2] / "formulations"
N = 200
"""Examples per fuzz test."""


def fuzz(max_examples: int = N) -> settings:
    """Derandomised settings: every run tries the same inputs; no deadline on a shared machine."""
    return settings(max_examples=max_examples, derandomize=True, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# ---------------------------------------------------------------- helpers


def outcome(tally, name: str, load: Callable[[], Any], path: Path | None = None) -> Any:
    """Run ``load``; an ``ArmpaError`` is an accepted outcome, anything else fails the test."""
    try:
        value = load()
    except ArmpaError as exc:
        tally[f"{name}:rejected"] += 1
        assert str(exc).strip(), "an error without a message"
        if path is not None and isinstance(exc, InputError) and "file" in str(exc):
            assert path.name in str(exc), f"error does not name the file: {exc}"
        return None
    tally[f"{name}:loaded"] += 1
    return value


_MISSING = object()


def _field(obj: Any, key: Any) -> Any:
    """``obj``'s field ``key`` (attribute, mapping key or sequence index), or ``_MISSING``."""
    if isinstance(key, int) and isinstance(obj, list | tuple) and -len(obj) <= key < len(obj):
        return obj[key]
    if isinstance(key, str):
        if isinstance(obj, dict):
            return obj.get(key, _MISSING)
        if key.isidentifier() and not key.startswith("_"):
            return getattr(obj, key, _MISSING)
    return _MISSING


def reflected(doc: Any, loaded: Any, path: str = "") -> int:
    """Check that every value of ``doc`` that ``loaded`` has a field for came through as written.

    A loader that accepts a document must not change what it was given: a
    number is read as that number (an integer where an integer was written
    may become the nearest float), a string as that string, and no
    NaN or infinity is accepted where the document had a finite number or
    none. Returns how many values were compared (fields the model names
    differently are not compared).
    """
    if doc is None:
        return 0  # None has no TOML form: the key is left out of the file
    if isinstance(doc, dict):
        return sum(reflected(v, f, f"{path}.{k}") for k, v in doc.items()
                   if (f := _field(loaded, k)) is not _MISSING)
    if isinstance(doc, list):
        if not isinstance(loaded, list | tuple | np.ndarray) or len(loaded) != len(doc):
            return 0  # read into another shape (a matrix, a set): compared by the caller
        return sum(reflected(v, loaded[i], f"{path}[{i}]") for i, v in enumerate(doc))
    if isinstance(doc, bool) or isinstance(loaded, bool | np.bool_):
        assert bool(loaded) == doc and isinstance(doc, bool), f"{path}: {doc!r} read as {loaded!r}"
        return 1
    if isinstance(doc, int | float):
        assert isinstance(loaded, int | float | np.number), f"{path}: {doc!r} read as {loaded!r}"
        if math.isnan(doc):
            assert math.isnan(loaded), f"{path}: NaN read as {loaded!r}"
        else:  # an integer read into a float field rounds as TOML's floats do (beyond 2**53)
            want = float(doc) if isinstance(loaded, float | np.floating) else doc
            assert loaded == want, f"{path}: {doc!r} read as {loaded!r}"
        return 1
    if isinstance(doc, str) and isinstance(loaded, str):
        assert loaded == doc, f"{path}: {doc!r} read as {loaded!r}"
        return 1
    return 0


def toml_value(v: Any) -> str | None:
    """``v`` as a TOML inline value (``None`` has no TOML form)."""
    if v is None:
        return None
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        text = repr(v)
        return text if any(c in text for c in ".e") else text + ".0"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        items = [t for t in (toml_value(x) for x in v) if t is not None]
        return "[" + ", ".join(items) + "]"
    if isinstance(v, dict):
        items = [f"{json.dumps(str(k))} = {t}" for k, x in v.items()
                 if (t := toml_value(x)) is not None]
        return "{" + ", ".join(items) + "}"
    raise TypeError(type(v))


def to_toml(doc: Any) -> str:
    """A TOML document for ``doc`` (a non-table root becomes the key ``value``)."""
    if not isinstance(doc, dict):
        doc = {"value": doc}
    lines = [f"{json.dumps(str(k))} = {t}" for k, v in doc.items()
             if (t := toml_value(v)) is not None]
    return "\n".join(lines) + "\n"


WEIRD = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.sampled_from([0, -1, 1, 2, 3, 10**9, -(10**9), 2**63 - 1]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 1e300, 1e-300]),
    st.text(max_size=10),
    st.sampled_from(["", "none", "image", "vortices", "book", "de", "nan", "x.png"]),
    st.lists(st.one_of(st.integers(-5, 5), st.floats(allow_nan=True)), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(-3, 3), max_size=2),
)
"""Values a user (or a broken file) might put where a field is expected."""


def _paths(obj: Any, prefix: tuple = ()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, (*prefix, i))


def _parent(doc: Any, path: tuple) -> Any:
    for p in path[:-1]:
        doc = doc[p]
    return doc


@st.composite
def mutated(draw, base: Any, max_changes: int = 3) -> Any:
    """``base`` with 1..max_changes values replaced, deleted or added."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, max_changes))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            return draw(WEIRD)
        path = draw(st.sampled_from(paths))
        parent = _parent(doc, path)
        op = draw(st.sampled_from(["replace", "replace", "delete", "add"]))
        if op == "replace":
            parent[path[-1]] = draw(WEIRD)
        elif op == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.sampled_from(["extra", "seed", "speed", "nodes", "sorce"]))] = draw(
                WEIRD)
        else:
            parent.append(draw(WEIRD))
    return doc


def fragments(*parts: str) -> st.SearchStrategy[str]:
    """Text made of a format's own pieces, so the fuzzer gets past the first byte."""
    return st.lists(st.sampled_from(parts), max_size=25).map("".join)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


def write(folder: Path, name: str, data: str | bytes) -> Path:
    p = folder / name
    if isinstance(data, str):
        p.write_bytes(data.encode("utf-8", "surrogatepass"))
    else:
        p.write_bytes(data)
    return p


RAW = st.one_of(st.binary(max_size=400), st.text(max_size=400).map(str.encode))

TOML_BITS = fragments(
    "[map]\n", "[vehicle]\n", "[current]\n", "[obstacles]\n", "[[obstacles.fixed]]\n",
    "[world]\n", "[network]\n", "[loop]\n", "[solvers]\n", "[solvers.de]\n", "[phi]\n",
    "[scenario]\n", "[world.vehicle]\n", "seed = ", "speed = ", "source = ", "kind = ",
    "pop_size = ", "budget = ", "name = ", "depth_min = ", "depth_max = ", "radius = ",
    "centre = ", "objective = ", "mission = ", "window_km = ", "n_nodes = ", "depth = ",
    '"none"', '"whitsunday"', '"synthetic"', '"uniform"', '"vortices"', '"image"', '"de"',
    '"ch6-s1"', '"book"', "[1, 2, 3]", "[]", "{}", "{ u = 1 }", "nan", "inf", "-inf", "-1",
    "0", "1e999", "99999999999999999999999", "3.5", "true", "=", '"', "[", "]", "\n",
    " ", "#", "\x00", "é",
)

JSON_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70),
              st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8)),
    lambda children: st.one_of(
        st.lists(children, max_size=5),
        st.dictionaries(
            st.one_of(st.sampled_from(["nodes", "edges", "start", "end", "budget", "u", "v",
                                       "task", "speed", "scores"]), st.text(max_size=5)),
            children, max_size=6),
    ),
    max_leaves=25,
)


# ---------------------------------------------------------------- network JSON

NETWORK = {
    "nodes": [[1000.0, 1000.0, 10.0], [2000.0, 1000.0, 20.0], [2000.0, 2000.0, 30.0],
              [1000.0, 2000.0, 40.0]],
    "edges": [{"u": 0, "v": 1, "task": {"priority": 5.0, "risk": 40.0, "duration": 90.0}},
              {"u": 1, "v": 2}, {"u": 2, "v": 3}, {"u": 0, "v": 3}],
    "start": 0,
    "end": 2,
    "budget": 10_000.0,
    "speed": 2.5,
    "scores": [0.0, 1.0, 2.0, 0.0],
    "neutral_weight": 1.0,
    "risk_floor": 0.01,
}


def _load_network(tally, folder: Path, text: str | bytes):
    from armpa_opt.mission.io import load_network

    p = write(folder, "network.json", text)
    return outcome(tally, "mission.io.load_network", lambda: load_network(p), p)


def network_as_written(doc: dict, net: Any) -> None:
    """A loaded network holds the document's nodes, ends and budget, and sound edge times."""
    assert net.n_nodes == len(doc["nodes"])
    assert (net.start, net.end) == (doc["start"], doc["end"])
    assert net.budget == doc["budget"] and math.isfinite(net.budget) and net.budget > 0
    assert np.all(np.isfinite(net.times)) and np.all(net.times >= 0)
    assert net.n_edges == len(doc["edges"])
    assert net.n_tasks == sum(1 for e in doc["edges"] if e.get("task") is not None)
    assert np.all(np.isfinite(net.weights)) and np.all(np.isfinite(net.scores))


def test_network_base_document_loads(folder, tally):
    net = _load_network(tally, folder, json.dumps(NETWORK))
    assert net is not None and net.n_nodes == 4 and net.n_tasks == 1
    network_as_written(NETWORK, net)


@fuzz(N)
@given(data=RAW)
def test_network_raw_bytes(folder, tally, data):
    _load_network(tally, folder, data)


@fuzz(N)
@given(value=JSON_VALUES)
def test_network_any_json_value(folder, tally, value):
    _load_network(tally, folder, json.dumps(value))


@fuzz(N * 2)
@given(doc=mutated(NETWORK))
def test_network_mutated_document(folder, tally, doc):
    net = _load_network(tally, folder, json.dumps(doc))
    if net is not None:
        network_as_written(doc, net)


@fuzz(N)
@given(cut=st.integers(0, len(json.dumps(NETWORK))))
def test_network_truncated(folder, tally, cut):
    net = _load_network(tally, folder, json.dumps(NETWORK)[:cut])
    assert net is None or cut == len(json.dumps(NETWORK))


# ---------------------------------------------------------------- orienteering text

OP_TEXT = "20 4\n0 0 0\n1 1 5\n2 1 3\n2 0 0\n"


def _load_op(tally, folder: Path, text: str | bytes, name: str = "op.txt"):
    from armpa_opt.mission.io import load_orienteering

    p = write(folder, name, text)
    return outcome(tally, "mission.io.load_orienteering", lambda: load_orienteering(p), p)


def test_orienteering_base_document_loads(folder, tally):
    net = _load_op(tally, folder, OP_TEXT)
    assert net is not None and net.n_nodes == 4 and net.budget == 20.0


@fuzz(N)
@given(data=RAW)
def test_orienteering_raw_bytes(folder, tally, data):
    _load_op(tally, folder, data)


NUMBER_TOKENS = st.one_of(
    st.integers(-(10**6), 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["nan", "inf", "-inf", "1e999", "-0", "x", "", "1,5", "0x10", "1_0"]),
)


@st.composite
def orienteering_rows(draw) -> list[list[str]]:
    """A valid instance's rows with a few tokens replaced, rows dropped or added."""
    rows = [line.split() for line in OP_TEXT.splitlines()]
    rows += [[str(draw(st.integers(-50, 50))), str(draw(st.floats(-50, 50))),
              str(draw(st.integers(0, 9)))] for _ in range(draw(st.integers(0, 5)))]
    for _ in range(draw(st.integers(0, 3))):
        i = draw(st.integers(0, len(rows) - 1))
        op = draw(st.sampled_from(["token", "token", "drop", "extra"]))
        if op == "token" and rows[i]:
            rows[i][draw(st.integers(0, len(rows[i]) - 1))] = draw(NUMBER_TOKENS)
        elif op == "drop":
            del rows[i]
            if not rows:
                break
        else:
            rows[i].append(draw(NUMBER_TOKENS))
    return rows


@fuzz(N)
@given(rows=st.one_of(orienteering_rows(),
                      st.lists(st.lists(NUMBER_TOKENS, max_size=4), max_size=8)),
       chao=st.booleans())
def test_orienteering_structured(folder, tally, rows, chao):
    text = "\n".join(" ".join(r) for r in rows) + "\n"
    _load_op(tally, folder, text, "chao_1.txt" if chao else "tsiligirides_x.txt")


# ---------------------------------------------------------------- world TOML

WORLD = {
    "seed": 3,
    "map": {"source": "none", "width_km": 2.0, "height_km": 2.0, "resolution": 50.0},
    "current": {"kind": "uniform", "u": 0.2, "v": -0.1},
    "obstacles": {"n_static": 1, "n_buoyant": 1, "sonar_range": 300.0,
                  "fixed": [{"kind": "buoyant", "centre": [500.0, 500.0, 10.0],
                             "radius": 30.0, "velocity": [0.1, 0.0, 0.0]}]},
    "vehicle": {"speed": 2.5, "u_max": 2.7, "depth_min": 0.0, "depth_max": 100.0},
}


def test_toml_writer_round_trips():
    for doc in (WORLD, NETWORK):
        assert tomllib.loads(to_toml(doc)) == doc


def _read_world(tally, folder: Path, text: str | bytes):
    from armpa_opt.world.world import read_world_config

    p = write(folder, "world.toml", text)
    return outcome(tally, "world.read_world_config", lambda: read_world_config(p), p)


def test_world_base_document_loads(folder, tally):
    from armpa_opt.world.world import load_world

    p = write(folder, "world.toml", to_toml(WORLD))
    world = outcome(tally, "world.load_world", lambda: load_world(p), p)
    assert world is not None and world.grid.shape == (40, 40)
    assert reflected(WORLD, _read_world(tally, folder, to_toml(WORLD))) >= 10


@fuzz(N)
@given(data=st.one_of(RAW, TOML_BITS.map(str.encode)))
def test_world_raw(folder, tally, data):
    _read_world(tally, folder, data)


@fuzz(N * 2)
@given(doc=mutated(WORLD))
def test_world_config_mutated(folder, tally, doc):
    cfg = _read_world(tally, folder, to_toml(doc))
    if cfg is not None:
        reflected(doc, cfg)


@fuzz(N // 2)
@given(section=st.sampled_from(["current", "obstacles", "vehicle"]), data=st.data())
def test_world_build_mutated(folder, tally, section, data):
    """Whole worlds are built from configs whose map stays small (building is the slow part)."""
    from armpa_opt.world.world import load_world

    doc = copy.deepcopy(WORLD)
    doc[section] = data.draw(mutated(WORLD[section]))
    p = write(folder, "world.toml", to_toml(doc))
    outcome(tally, "world.load_world", lambda: load_world(p), p)


# ---------------------------------------------------------------- mission formulation TOML

MISSION = tomllib.loads((FORMULATIONS / "mission_ch5.toml").read_text(encoding="utf-8"))


def _load_formulation(tally, folder: Path, text: str | bytes):
    from armpa_opt.mission.config import load_formulation

    p = write(folder, "mission.toml", text)
    return outcome(tally, "mission.config.load_formulation", lambda: load_formulation(p), p)


def test_mission_base_document_loads(folder, tally):
    f = _load_formulation(tally, folder, to_toml(MISSION))
    assert f is not None and f.objective == "book"
    assert reflected(MISSION, f) >= 5


@fuzz(N)
@given(data=st.one_of(RAW, TOML_BITS.map(str.encode)))
def test_mission_formulation_raw(folder, tally, data):
    _load_formulation(tally, folder, data)


@fuzz(N * 2)
@given(doc=mutated(MISSION))
def test_mission_formulation_mutated(folder, tally, doc):
    f = _load_formulation(tally, folder, to_toml(doc))
    if f is not None:
        reflected(doc, f)


# ---------------------------------------------------------------- ARMPA (Synchron) TOML

ARMPA = tomllib.loads((FORMULATIONS / "armpa_ch7.toml").read_text(encoding="utf-8"))


def _read_armpa(tally, folder: Path, text: str | bytes):
    from armpa_opt.synchron.config import read_config

    p = write(folder, "armpa.toml", text)
    return outcome(tally, "synchron.read_config", lambda: read_config(p), p)


def test_armpa_base_document_loads(folder, tally):
    cfg = _read_armpa(tally, folder, to_toml(ARMPA))
    assert cfg is not None and reflected(ARMPA, cfg) >= 20


@fuzz(N)
@given(data=st.one_of(RAW, TOML_BITS.map(str.encode)))
def test_armpa_config_raw(folder, tally, data):
    _read_armpa(tally, folder, data)


@fuzz(N * 2)
@given(doc=mutated(ARMPA))
def test_armpa_config_mutated(folder, tally, doc):
    cfg = _read_armpa(tally, folder, to_toml(doc))
    if cfg is not None:
        reflected(doc, cfg)


# ---------------------------------------------------------------- motion scenario TOML

SCENARIO = tomllib.loads((FORMULATIONS / "motion_ch6_s2.toml").read_text(encoding="utf-8"))


def _load_scenario(tally, folder: Path, text: str | bytes):
    from armpa_opt.motion.scenarios import load_scenario_config

    p = write(folder, "scenario.toml", text)
    return outcome(tally, "motion.load_scenario_config", lambda: load_scenario_config(p), p)


def test_scenario_base_document_loads(folder, tally):
    cfg = _load_scenario(tally, folder, to_toml(SCENARIO))
    assert cfg is not None and reflected(SCENARIO["scenario"], cfg) >= 5


@fuzz(N)
@given(data=st.one_of(RAW, TOML_BITS.map(str.encode)))
def test_scenario_raw(folder, tally, data):
    _load_scenario(tally, folder, data)


@fuzz(N)
@given(doc=mutated(SCENARIO))
def test_scenario_mutated(folder, tally, doc):
    cfg = _load_scenario(tally, folder, to_toml(doc))
    if cfg is not None:
        reflected(doc.get("scenario"), cfg)


# ---------------------------------------------------------------- study spec TOML

STUDY = tomllib.loads((FORMULATIONS.parent / "studies" / "ch5_montecarlo.toml").read_text(
    encoding="utf-8"))


def _load_study(tally, folder: Path, text: str | bytes):
    from armpa_opt.studies.spec import load_spec

    p = write(folder, "study.toml", text)
    return outcome(tally, "studies.load_spec", lambda: load_spec(p), p)


def test_study_base_document_loads(folder, tally):
    spec = _load_study(tally, folder, to_toml(STUDY))
    assert spec is not None and reflected(STUDY, spec) >= 10


@fuzz(N // 2)
@given(data=st.one_of(RAW, TOML_BITS.map(str.encode)))
def test_study_raw(folder, tally, data):
    _load_study(tally, folder, data)


@fuzz(N)
@given(doc=mutated(STUDY))
def test_study_mutated(folder, tally, doc):
    spec = _load_study(tally, folder, to_toml(doc))
    if spec is not None:
        reflected(doc, spec)


# ---------------------------------------------------------------- map files (.npz) and images


def _npz(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _load_grid(tally, folder: Path, data: bytes):
    from armpa_opt.world.grid import GridMap

    p = write(folder, "map.npz", data)
    return outcome(tally, "world.GridMap.load", lambda: GridMap.load(p), p)


@fuzz(N)
@given(data=RAW)
def test_grid_raw_bytes(folder, tally, data):
    _load_grid(tally, folder, data)


ARRAYS = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=6).map(np.array),
    st.lists(st.lists(st.floats(-2, 2), min_size=2, max_size=2), max_size=4).map(np.array),
    st.sampled_from([np.array("text"), np.array([[1.0, 0.5], [0.0, 1.0]]), np.array(3.0),
                     np.zeros((0, 3)), np.array([1, 2, 3]), np.array([np.nan, 0.0]),
                     np.array([[True, False]]), np.array([1 + 2j])]),
)


VALUES = st.tuples(st.integers(1, 6), st.integers(1, 6)).flatmap(
    lambda shape: st.lists(st.sampled_from([0.0, 0.3, 0.8, 1.0]), min_size=shape[0] * shape[1],
                           max_size=shape[0] * shape[1]).map(lambda v: np.reshape(v, shape)))


@fuzz(N)
@given(values=st.one_of(VALUES, ARRAYS),
       origin=st.one_of(st.tuples(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4)).map(np.array),
                        ARRAYS),
       resolution=st.one_of(st.floats(0.1, 100.0).map(np.array), ARRAYS),
       drop=st.sampled_from([None, None, None, "values", "origin", "resolution"]))
def test_grid_structured(folder, tally, values, origin, resolution, drop):
    arrays = {"values": values, "origin": origin, "resolution": resolution}
    if drop:
        del arrays[drop]
    _load_grid(tally, folder, _npz(**arrays))


def _png() -> bytes:
    from PIL import Image

    img = np.zeros((12, 12, 3), dtype=np.uint8)
    img[:, :6] = (30, 90, 200)
    img[:, 6:] = (150, 110, 60)
    buf = io.BytesIO()
    Image.fromarray(img, mode="RGB").save(buf, format="PNG")
    return buf.getvalue()


PNG = _png()


def _read_image(tally, folder: Path, data: bytes, name: str = "map.png"):
    from armpa_opt.world.imagemap import read_image

    p = write(folder, name, data)
    return outcome(tally, "world.imagemap.read_image", lambda: read_image(p), p)


@fuzz(N)
@given(data=RAW, name=st.sampled_from(["map.png", "map.jpg", "map.gif", "map"]))
def test_image_raw_bytes(folder, tally, data, name):
    _read_image(tally, folder, data, name)


@fuzz(N)
@given(cut=st.integers(0, len(PNG)), flips=st.lists(
    st.tuples(st.integers(0, len(PNG) - 1), st.integers(0, 255)), max_size=4))
def test_image_damaged_png(folder, tally, cut, flips):
    data = bytearray(PNG)
    for at, byte in flips:
        data[at] = byte
    _read_image(tally, folder, bytes(data[:cut]))


def test_image_map_from_damaged_png_is_clear(folder, tally):
    from armpa_opt.world.imagemap import map_from_image

    p = write(folder, "half.png", PNG[: len(PNG) // 2])
    assert outcome(tally, "world.imagemap.map_from_image", lambda: map_from_image(p), p) is None
    p = write(folder, "whole.png", PNG)
    grid = outcome(tally, "world.imagemap.map_from_image", lambda: map_from_image(p), p)
    assert grid is not None and grid.shape == (12, 12)


# ---------------------------------------------------------------- the edges of the formats


@pytest.mark.parametrize("text", [
    "[" * 5000 + "]" * 5000,
    "1" * 5000,
    '{"nodes": ' + "[" * 3000 + "]" * 3000 + "}",
])
def test_network_json_limits(folder, tally, text):
    assert _load_network(tally, folder, text) is None


@pytest.mark.parametrize("text", [
    "a = " + "[" * 5000 + "]" * 5000,
    "seed = " + "1" * 5000,
    "seed = 1\n" + "\x00",
    "\ufeffseed = 1\n",
])
def test_world_toml_limits(folder, tally, text):
    cfg = _read_world(tally, folder, text)
    assert cfg is None or cfg.seed == 1


def test_missing_and_folder_inputs_name_the_file(folder):
    from armpa_opt.mission.io import load_network, load_orienteering
    from armpa_opt.synchron.config import read_config
    from armpa_opt.world.imagemap import read_image
    from armpa_opt.world.world import read_world_config

    for load in (load_network, load_orienteering, read_world_config, read_config, read_image):
        with pytest.raises(InputError, match=r"no_such\.file: file does not exist"):
            load(folder / "no_such.file")
        with pytest.raises(InputError, match="folder"):
            load(folder)


# ---------------------------------------------------------------- --set KEY=VALUE

SET_ITEMS = st.one_of(
    st.text(max_size=30),
    st.tuples(st.sampled_from(["pop_size", "vehicle.speed", "a.b.c", "", ".", "x..y", " k "]),
              st.one_of(TOML_BITS, st.text(max_size=10))).map("=".join),
    st.just("big=" + "9" * 5000),
    st.just("deep=" + "[" * 3000 + "]" * 3000),
)


@fuzz(N)
@given(items=st.lists(SET_ITEMS, max_size=4))
def test_cli_set_values(tally, items):
    from armpa_opt.core.config import parse_assignments

    parsed = outcome(tally, "core.parse_assignments", lambda: parse_assignments(items, "--set"))
    assert parsed is None or isinstance(parsed, dict)


@pytest.mark.parametrize("text, field", [
    ('[map]\nsource = "none"\nwidth_km = 200.0\nheight_km = 200.0\nresolution = 0.5\n', "map"),
    ('[map]\nsource = "synthetic"\nresolution = 0.001\n', "map"),
    ("[current]\nupdate_period = 0.001\n", "current"),
])
def test_world_sizes_that_would_exhaust_the_machine_are_refused(folder, text, field):
    """Huge grids or current tables are refused when read, before anything is allocated."""
    from armpa_opt.core.errors import ConfigError
    from armpa_opt.world.world import read_world_config

    with pytest.raises(ConfigError, match="at most") as info:
        read_world_config(write(folder, "huge.toml", text))
    assert info.value.field == field
