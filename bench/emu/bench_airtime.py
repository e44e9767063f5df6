"""Emulator throughput with the airtime model off and on (run by `make bench`).

Prints one JSON object per configuration and radio: the emulator's defaults, then the same run
with `--phy-mbps 1` (ESP-NOW's default rate: the busiest channel) and `--phy-mbps 54`. The
collective is bench_emu.py's 9- and 64-module complete-subgraph collectives, over shorter
simulated spans. SYNCGRAPH_EMU and SYNCGRAPH_EMU_SIM_SCALE work as there.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_emu import EMU, edges_complete, inter_links, run  # noqa: E402

RADIOS: tuple[tuple[str, ...], ...] = ((), ("--phy-mbps", "1"), ("--phy-mbps", "54"))


def main() -> int:
    if not EMU.exists():
        print(f"{EMU} not built (make build, or set SYNCGRAPH_EMU)", file=sys.stderr)
        return 1
    for modules, sim_seconds in ((9, 120), (64, 20)):
        edges = edges_complete(modules, 200) + inter_links(200, modules)
        off = None
        for radio in RADIOS:
            r = run(f"{modules} modules, complete subgraphs + 6 inter links", modules, edges, sim_seconds, radio)
            r["bench"] = "emu_airtime"
            r["airtime_model"] = bool(radio)
            # The emulator's own CPU time is the steadier figure on a shared machine.
            cpu_rate = r["sim_seconds_per_emulator_cpu_second"]
            if off is None:
                off = cpu_rate
            r["cpu_rate_vs_off"] = round(cpu_rate / off, 3) if off and cpu_rate else None
            print(json.dumps(r), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
