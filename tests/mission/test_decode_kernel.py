"""The compiled priority decoding gives the routes of the numpy walk."""

import numpy as np
import pytest

from armpa_opt.mission import decode, decode_batch, generate_network, routes_from_batch
from armpa_opt.mission.decode import _decode_batch_numpy
from armpa_opt.world import GridMap, _kernels

pytestmark = pytest.mark.skipif(not _kernels.AVAILABLE, reason="numba not installed")


@pytest.mark.parametrize("n_nodes,seed", [(12, 1), (30, 2), (50, 3)])
def test_kernel_matches_numpy_walk(n_nodes, seed):
    net = generate_network(GridMap.all_water(), n_nodes=n_nodes, seed=seed)
    rng = np.random.default_rng(seed)
    keys = rng.uniform(-100, 100, (300, net.n_nodes))
    keys[:20] = np.round(keys[:20] / 50) * 50  # ties: the first node wins, as argmax
    fast = routes_from_batch(*decode_batch(net, keys))
    ref = routes_from_batch(*_decode_batch_numpy(net, keys))
    assert fast == ref
    assert [tuple(decode(net, k)) for k in keys[:30]] == fast[:30]
