"""The TSPLIB / OPLib reader: distance functions, formats, corner cases, bundled references."""

import math

import numpy as np
import pytest

from armpa_opt.core.errors import InputError
from armpa_opt.mission import load_network
from armpa_opt.mission.evaluate import route_metrics
from armpa_opt.mission.tsplib import (
    check_tour,
    distance_matrix,
    explicit_matrix,
    oplib_instances,
    oplib_path,
    oplib_reference,
    oplib_size,
    parse_tour,
    parse_tsplib,
    read_tsplib,
)

SMALL = """NAME : tiny
COMMENT : four points
TYPE : OP
DIMENSION : 4
COST_LIMIT : 30
EDGE_WEIGHT_TYPE : EUC_2D
NODE_COORD_SECTION
1 0 0
2 3 4
3 3.4 0
4 0 10.5
NODE_SCORE_SECTION
1 5
2 1
3 2
4 3
DEPOT_SECTION
1
-1
EOF
"""


def test_euc_2d_rounds_to_the_nearest_integer():
    inst = parse_tsplib(SMALL)
    D = inst.distances
    assert D[0, 1] == 5  # 3-4-5
    assert D[0, 2] == 3  # 3.4 -> 3
    assert D[0, 3] == 11  # 10.5 -> nint = 11 (TSPLIB: (int)(x + 0.5))
    assert D[1, 2] == math.floor(math.hypot(0.4, 4) + 0.5)
    assert np.array_equal(D, D.T) and np.all(np.diag(D) == 0)


def test_network_is_a_depot_tour_on_explicit_times():
    net = parse_tsplib(SMALL).network()
    assert net.is_tour and net.start == 0 and net.budget == 30
    assert net.n_edges == 6
    assert net.time_matrix[0, 3] == 11  # the rounded distance, not the Euclidean 10.5
    m = route_metrics(net, [0, 1, 2, 0])
    assert m["weight"] == 5 + 1 + 2  # the depot's score once
    assert m["route_time"] == 5 + 4 + 3


@pytest.mark.parametrize(
    "variant",
    [
        SMALL.replace("DIMENSION : 4", "DIMENSION: 4").replace("TYPE : OP", "TYPE:OP"),
        SMALL.replace("COST_LIMIT : 30", "COST_LIMIT :30").replace("EOF\n", ""),
        SMALL.replace("NODE_COORD_SECTION", "NODE_COORD_SECTION :"),
        SMALL.replace("1 0 0", "  1   0   0  ").replace("\n2 3 4", "\n\n2\t3\t4"),
        SMALL.replace("COMMENT : four points", "COMMENT : a : b\nCOMMENT : more"),
        # the specification keywords in another order
        "\n".join([*SMALL.splitlines()[2:6][::-1], *SMALL.splitlines()[:2],
                   *SMALL.splitlines()[6:]]),
    ],
)
def test_spacing_order_comments_and_eof_are_tolerated(variant):
    a, b = parse_tsplib(SMALL), parse_tsplib(variant)
    assert np.array_equal(a.distances, b.distances)
    assert np.array_equal(a.scores, b.scores) and a.cost_limit == b.cost_limit


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (("TYPE : OP", "TYPE : CVRP"), "TYPE"),
        (("EDGE_WEIGHT_TYPE : EUC_2D", "EDGE_WEIGHT_TYPE : XRAY"), "EDGE_WEIGHT_TYPE"),
        (("DIMENSION : 4", "DIMENSION : 5"), "node 5 is missing"),
        (("DIMENSION : 4", "DIMENSION : four"), "DIMENSION"),
        (("4 3\nDEPOT", "4 -3\nDEPOT"), "scores must be >= 0"),
        (("3 3.4 0", "3 3.4 zero"), "not a number"),
        (("3 3.4 0", "2 3.4 0"), "given twice"),
        (("DEPOT_SECTION\n1", "DEPOT_SECTION\n9"), "DEPOT_SECTION"),
        (("COST_LIMIT : 30", "COST_LIMIT : -1"), "COST_LIMIT"),
        (("COMMENT : four points", "COLOUR : blue"), "unknown keyword 'COLOUR'"),
        (("DEPOT_SECTION", "FIXED_EDGES_SECTION"), "not supported"),
        (("NODE_SCORE_SECTION", "NODE_SCORE_SECTIO"), "unknown keyword|outside a section"),
    ],
)
def test_bad_files_name_the_field(change, match):
    with pytest.raises(InputError, match=match):
        parse_tsplib(SMALL.replace(*change), name="bad.oplib")


def test_missing_score_section_is_not_an_orienteering_instance():
    text = SMALL[: SMALL.index("NODE_SCORE_SECTION")] + "EOF\n"
    with pytest.raises(InputError, match="NODE_SCORE_SECTION"):
        parse_tsplib(text.replace("TYPE : OP", "TYPE : TSP"))


def test_without_cost_limit_a_budget_is_needed():
    inst = parse_tsplib(SMALL.replace("COST_LIMIT : 30\n", ""))
    with pytest.raises(InputError, match="COST_LIMIT"):
        inst.network()
    assert inst.network(budget=12.0).budget == 12.0


def test_att_ceil_man_max_distances():
    c = np.array([[0.0, 0.0], [10.0, 0.0], [3.0, 4.2]])
    att = distance_matrix(c, "ATT")
    r = math.sqrt(100 / 10)  # 3.162...: nint 3 < r, so 4
    assert att[0, 1] == 4 and att[0, 1] >= r
    assert distance_matrix(c, "CEIL_2D")[0, 2] == math.ceil(math.hypot(3, 4.2))
    assert distance_matrix(c, "MAN_2D")[0, 2] == math.floor(7.2 + 0.5)
    assert distance_matrix(c, "MAX_2D")[0, 2] == 4


def test_geo_matches_the_tsplib_definition():
    # TSPLIB 95's formula written out once by hand for one pair (DDD.MM coordinates)
    a, b = (16.47, 96.10), (40.31, -3.42)
    def rad(x):
        deg = math.trunc(x)
        return 3.141592 * (deg + 5.0 * (x - deg) / 3.0) / 180.0
    q1 = math.cos(rad(a[1]) - rad(b[1]))
    q2 = math.cos(rad(a[0]) - rad(b[0]))
    q3 = math.cos(rad(a[0]) + rad(b[0]))
    want = int(6378.388 * math.acos(0.5 * ((1 + q1) * q2 - (1 - q1) * q3)) + 1.0)
    assert distance_matrix(np.array([a, b]), "GEO")[0, 1] == want


@pytest.mark.parametrize(
    "fmt",
    ["FULL_MATRIX", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW", "LOWER_DIAG_ROW",
     "UPPER_COL", "LOWER_COL", "UPPER_DIAG_COL", "LOWER_DIAG_COL"],
)
def test_every_explicit_format_gives_the_same_matrix(fmt):
    rng = np.random.default_rng(0)
    n = 5
    M = rng.integers(1, 50, (n, n)).astype(float)
    M = np.triu(M, 1) + np.triu(M, 1).T
    if fmt == "FULL_MATRIX":
        values = M.ravel()
    else:
        diag = "DIAG" in fmt
        # row-wise upper = column-wise lower (read the same numbers in the same order)
        upper_rows = fmt.startswith("UPPER") == fmt.endswith("ROW")
        k = 0 if diag else 1
        idx = np.triu_indices(n, k) if upper_rows else np.tril_indices(n, -k)
        values = M[idx]
    assert np.array_equal(explicit_matrix(values, n, fmt), M)
    with pytest.raises(InputError, match=fmt):
        explicit_matrix(values[:-1], n, fmt)


def test_tour_file_is_read_and_checked():
    sol = parse_tour(
        "NAME : tiny\nTYPE : OP\nROUTE_NODES : 3\nROUTE_SCORE : 8\nROUTE_COST : 12\n"
        "NODE_SEQUENCE_SECTION\n1\n2\n3\n-1\nEOF\n"
    )
    assert sol.route == (0, 1, 2, 0)
    net = parse_tsplib(SMALL).network()
    chk = check_tour(net, sol.route)
    assert chk.feasible and chk.score == sol.score and chk.cost == sol.cost
    over = check_tour(net.replace(budget=11.0), sol.route)
    assert not over.feasible and "over budget" in over.problems
    with pytest.raises(InputError, match="ROUTE_NODES"):
        parse_tour("ROUTE_NODES : 4\nNODE_SEQUENCE_SECTION\n1\n2\n3\n-1\n")


def test_bundled_oplib_has_every_gen1_3_instance_up_to_400_nodes():
    names = oplib_instances()
    assert len(names) == 3 * 45
    assert {"kroA150-gen3", "eil51-gen1", "rd400-gen2", "gr48-gen1"} <= set(names)
    sizes = [read_tsplib(oplib_path(n)).dimension for n in names]
    assert max(sizes) == 400 and sizes == sorted(sizes)
    assert sizes == [oplib_size(n) for n in names]
    with pytest.raises(InputError, match="unknown OPLib instance"):
        oplib_path("kroA150-gen9")


# EA4OP's tours were written before OPLib corrected the Gen3 scores of 8 instances
# (distances to the depot rounded first); of those with n <= 400 three change
STALE_GEN3 = {"a280-gen3": (8684, 7720), "rat195-gen3": (6139, 6141), "tsp225-gen3": (7488, 7584)}


@pytest.mark.parametrize("name", oplib_instances())
def test_every_reference_tour_recomputes(name):
    """Each EA4OP tour is feasible and its length matches the file to the unit: this checks
    every distance function (EUC_2D, ATT, GEO, EXPLICIT formats) on real instances."""
    net = load_network(oplib_path(name))
    ref = oplib_reference(name)
    chk = check_tour(net, ref.route)
    assert chk.feasible, chk.problems
    assert chk.cost == ref.cost and chk.cost <= net.budget
    if name in STALE_GEN3:
        assert (ref.score, chk.score) == STALE_GEN3[name]
    else:
        assert chk.score == ref.score


@pytest.mark.parametrize("name,solver", [("att48-gen3", "de-ls"), ("gr96-gen2", "pso-ls"),
                                         ("eil51-gen1", "milp-bc")])
def test_solver_tours_hold_against_the_file_itself(name, solver):
    """A solver's reported score and length, recomputed from the parsed file alone.

    The distances come from the TSPLIB distance function on the file's coordinates
    (not from the network the solver saw), the scores from its score section; the
    tour must be a circuit through the depot within COST_LIMIT.
    """
    from armpa_opt.mission.solvers import get_solver
    from armpa_opt.mission.tsplib import read_tsplib

    inst = read_tsplib(oplib_path(name))
    net = inst.network()
    settings = {"time_limit": 120.0} if solver == "milp-bc" else {}
    res = get_solver(solver).solve(net, seed=3, **settings)
    r = list(res.solution)
    assert r[0] == r[-1] == inst.depot and len(set(r[:-1])) == len(r) - 1 >= 3
    length = sum(inst.distances[a, b] for a, b in zip(r, r[1:], strict=False))
    assert length <= inst.cost_limit
    assert res.metrics["route_time"] == length
    assert res.metrics["weight"] == res.objective == inst.scores[r[:-1]].sum()
