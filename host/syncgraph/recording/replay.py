"""Turn a ``.sglog`` back into a Recording, exactly as the session decoded it live."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from syncgraph.proto import generated as g
from syncgraph.proto.framing import FrameDecoder
from syncgraph.recording.model import Recording, from_telemetry
from syncgraph.recording.sglog import FROM_DEVICE, NOTE, read_sglog


def replay(path: str | Path) -> tuple[dict[str, Any], Recording, dict[str, int]]:
    """Decode every frame the device sent; return (log metadata, recording, counts).

    counts: frames from the device, frames to it, frames that failed to decode, link
    gaps, and how many of each message kind arrived.

    A ``recording_end`` note (``record`` writes one where its recording ended) ends the
    recording: what the device sent after it (while it was being stopped) is counted, not kept.
    """
    meta, frames = read_sglog(path)
    dec = FrameDecoder()
    tel: list[bytes] = []
    rx_s: list[float] = []
    learner: list[Any] = []
    logs: list[Any] = []
    gaps: list[dict[str, Any]] = []
    counts = {"rx_frames": 0, "tx_frames": 0, "bad_frames": 0, "gaps": 0}
    ended = False
    for f in frames:
        if f.direction == NOTE:
            note = f.note()
            if note is not None and note.get("type") == "recording_end":
                ended = True
            elif ended:
                continue
            elif note is not None and note.get("type") == "gap":
                gaps.append(dict(note, after_sample=len(tel)))  # placed by the log's own order
                counts["gaps"] += 1
            elif note is not None and note.get("type") == "gap_end" and gaps:
                gaps[-1].update({k: v for k, v in note.items() if k != "type"})
            continue
        if f.direction != FROM_DEVICE:
            counts["tx_frames"] += 1
            continue
        counts["rx_frames"] += 1
        for item in dec.feed(f.raw):
            cls = g.SERIAL_MESSAGES.get(getattr(item, "msg_id", -1))
            if cls is None or not hasattr(item, "payload"):
                counts["bad_frames"] += 1
                continue
            counts[cls.NAME] = counts.get(cls.NAME, 0) + 1
            if ended:
                continue
            if cls is g.Telemetry:
                tel.append(bytes(item.payload))
                rx_s.append(f.t_ns / 1e9)
            elif cls is g.LearnerEvent:
                learner.append(item.message if getattr(item, "message", None) else cls.decode(item.payload))
            elif cls is g.Log:
                logs.append(item.message if getattr(item, "message", None) else cls.decode(item.payload))
    modules = meta.get("modules")
    return meta, from_telemetry(tel, rx_s, learner, logs, modules=modules, gaps=gaps), counts
