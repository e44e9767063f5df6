"""Turns host_campaign.py's JSON into figure lines for reliability_report.py.

Each figure names the campaign step that measured it ("host_campaign.py: STEP");
reliability_report.py's table files the steps under the report's checks.

Usage: host_figures.py CAMPAIGN.json FIGURES.jsonl (appends; variant from SG_REL_FULL).
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any


def figures(c: dict[str, Any], variant: str) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []

    def fig(step: str, what: str, value: Any, unit: str, criterion: str, ok: bool, trials: int) -> None:
        out.append({"test": f"host_campaign.py: {step}", "what": what, "value": value, "unit": unit,
                    "criterion": criterion,
                    "pass": bool(ok), "trials": trials, "variant": variant})

    lo = c["loader_fuzz"]
    fig("loader_fuzz", "topology loader: mutated/random files raising anything but TopologyError",
        lo.get("other_exception", 0 if lo["pass"] else 1), "files", "0", lo["pass"], lo.get("cases", 0))
    de = c["decoder_fuzz"]
    fig("decoder_fuzz", "host frame decoder: frames accepted from random bytes",
        de.get("false_frames", 0 if de["pass"] else 1),
        "frames", "0", de["pass"], de.get("random_bytes", 0))
    mm = c["schema_mismatch"]
    fig("schema_mismatch", f"host refuses a foreign schema ({mm['error_class']}, both fingerprints named)",
        round(mm["refused_after_s"], 3), "s", "distinct error, both fingerprints", mm["pass"], 1)
    ma = c["malformed_files"]
    sent = sum(r["bytes_to_port"] for r in ma["cases"].values())
    fig("malformed_files",
        f"malformed topology files pushed by the CLI ({len(ma['cases'])} kinds): bytes reaching the port",
        sent, "bytes", "0, exit != 0, file and field named", ma["pass"], len(ma["cases"]))
    li = c["link_loss"]
    for name in ("proxy_cut", "cli_record_reset", "pty_reappear"):
        s = li[name]
        fig("link_loss", f"link loss ({name.replace('_', ' ')}): reconnect latency", s.get("reconnect_latency_s"), "s",
            "< 3, gap marked, nothing lost", s["pass"], 1)
    for name in ("count_lockstep", "count_realtime"):
        s = li[name]
        fig("link_loss", f"good telemetry frames the host counted ({name.split('_')[1]}, tick 5 ms; "
                f"device sent {s['device_telemetry_tx']})",
            s["host_good_telemetry"], "frames", "= device's telemetry_tx", s["pass"], s["device_telemetry_tx"])
    hp = c.get("hostile_peers")
    if hp:
        for name, r in hp.items():
            if not isinstance(r, dict):
                continue
            size = f"{r['junk_bytes'] / 2**20:g} MB of " if r["junk_bytes"] else ""
            if name in ("random_bytes", "no_delimiter"):
                fig("hostile_peers",
                    f"host receive path, peer sends {size}{name.replace('_', ' ')}: reply processed after the junk "
                    f"ended (all of it took {r['seconds']:.2f} s, {r['junk_mb_per_s']:.0f} MB/s)",
                    round(r["after_junk_s"], 3) if r["after_junk_s"] is not None else None, "s", "<= 1",
                    r["pass"], r["bytes_rx_timed_run"])
            else:
                what = {"flood": "reply processed amid a flood of junk and stray replies",
                        "half_close": "peer half-closes mid-frame: loss noticed",
                        "silent": "silent peer: timeout raised beyond the request's own timeout"}[name]
                late = r["seconds"] - (r["timeout_s"] if name == "silent" else 0.0)
                fig("hostile_peers", f"host receive path, {what}", round(late, 3), "s", "<= 1", r["pass"], 1)
            fig("hostile_peers", f"host receive path ({name.replace('_', ' ')}): peak traced memory "
                   f"(unfinished frame peaked at {r['peak_pending_bytes']} of {r['pending_cap_bytes']} bytes)",
                r["peak_traced_bytes"], "bytes", "< 1 MiB, frame buffer <= cap", r["pass"], r["bytes_rx_timed_run"])
    lt = c.get("loader_time")
    if lt:
        worst = max(lt["files"].items(), key=lambda kv: kv[1]["cpu_s"])
        fig("loader_time", f"topology loader: slowest of {len(lt['files'])} hostile files within 1 MiB ({worst[0]}, "
                f"{worst[1]['outcome'][:40]})", round(lt["worst_cpu_s"], 3), "CPU s", f"<= {lt['limit_s']:g}",
            lt["pass"], len(lt["files"]))
    return out


def main() -> int:
    campaign = json.loads(Path(sys.argv[1]).read_text())
    variant = "full" if os.environ.get("SG_REL_FULL") == "1" else "small"
    with open(sys.argv[2], "a") as f:
        for row in figures(campaign, variant):
            f.write(json.dumps(row) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
