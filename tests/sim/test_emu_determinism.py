"""Same seed, options and request sequence: byte-identical telemetry. The
realistic plant and a lossy, jittery, reordering radio are used on purpose:
everything random must come from the seed."""
from __future__ import annotations

from emu_client import EmuClient, complete_subgraph_edges
from syncgraph.proto import framing
from syncgraph.proto import generated as g

ARGS = ("--loss", "0.05", "--burst", "2", "--jitter-us", "1500", "--duplicate", "0.02", "--reorder", "0.02",
        "--encoder-noise", "0.002")


def session(seed: int) -> list[bytes]:
    with EmuClient(*ARGS, modules=6, seed=seed) as c:
        c.hello()
        c.push_table([1000] * 12, complete_subgraph_edges(6, 200))
        c.start()
        c.step(40)
        c.ok(g.ModuleControl(module=1, op=g.ModuleOp.deactivate))
        c.ok(g.SimFault(fault=g.Fault.reboot_module, target=3, value=0))
        # several sim_steps sent back to back: requests are taken between steps only
        for _ in range(3):
            c.write(framing.encode_frame(g.SimStep(ticks=10), c.next_seq()))
        c.step(10)
        c.ok(g.ModuleControl(module=1, op=g.ModuleOp.reactivate))
        c.ok(g.SimRadio(loss=0.2, burst_len=1, latency_us=4000, jitter_us=2000, duplicate=0, reorder=0))
        c.step(60)
        return list(c.telemetry_payloads)


def test_same_seed_same_telemetry_bytes() -> None:
    a, b = session(7), session(7)
    assert len(a) == 40 + 40 + 60
    assert a == b


def test_another_seed_other_telemetry() -> None:
    assert session(7) != session(8)
