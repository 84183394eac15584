"""Mission layer (book chapter 5): operation networks, route decoding and evaluation.

The solvers live in :mod:`armpa_opt.mission.solvers` (registry ``REGISTRY``).
"""

from armpa_opt.mission.decode import decode, decode_batch, encode, routes_from_batch
from armpa_opt.mission.evaluate import (
    CostWeights,
    check_route,
    check_structure,
    mission_cost,
    route_metrics,
    route_time,
)
from armpa_opt.mission.generate import NetworkConfig, generate_network
from armpa_opt.mission.io import (
    builtin_optima,
    builtin_orienteering,
    list_builtin_orienteering,
    load_network,
    load_orienteering,
    network_from_dict,
    network_to_dict,
    parse_orienteering,
    save_network,
)
from armpa_opt.mission.network import OperationNetwork, Task
from armpa_opt.mission.problem import OBJECTIVES, MissionProblem

__all__ = [
    "OBJECTIVES",
    "CostWeights",
    "MissionProblem",
    "NetworkConfig",
    "OperationNetwork",
    "Task",
    "builtin_optima",
    "builtin_orienteering",
    "check_route",
    "check_structure",
    "decode",
    "decode_batch",
    "encode",
    "generate_network",
    "list_builtin_orienteering",
    "load_network",
    "load_orienteering",
    "mission_cost",
    "network_from_dict",
    "network_to_dict",
    "parse_orienteering",
    "route_metrics",
    "route_time",
    "routes_from_batch",
    "save_network",
]
