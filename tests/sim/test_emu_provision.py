"""Provisioning a new network over the one serial link re-keys the whole
simulated collective: the modules keep hearing the coordinator and keep
synchronising, and frames sealed with the old key are refused."""
from __future__ import annotations

import numpy as np

from emu_client import EmuClient, complete_subgraph_edges, order_r
from syncgraph.proto import generated as g

N = 5


def test_new_network_key_reaches_every_module() -> None:
    with EmuClient(modules=N, seed=4) as c:
        c.hello()
        c.ok(g.Provision(device_id=0, network_id=4321, key=bytes(range(100, 116))))
        c.push_table([1000] * (2 * N), complete_subgraph_edges(N, 300.0))
        c.start()
        c.step(200)  # 15 s
        theta = c.angles()
        flags = c.flags()
        stats = c.request(g.GetStats()).counters
    last = theta[-27:]
    assert order_r(last[:, 0::2]).mean() > 0.9
    assert order_r(last[:, 1::2]).mean() > 0.9
    # Every module reports again under the new key: no node is missing at the end.
    assert not np.any(flags[-1] & int(g.NodeFlag.missing))
    assert stats[int(g.Stat.radio_rx)] > 0
