"""The syncgraph wire protocol: generated codec plus framing, radio sealing,
telemetry fast path and the graph-table blob. See protocol/SPEC.md."""
from . import generated
from .errors import FingerprintMismatchError, ProtocolError
from .framing import Frame, FrameDecoder, FrameError, ReplayGuard, encode_frame, open_radio, seal
from .generated import FINGERPRINT, PROTOCOL_VERSION, Status
from .table_blob import GraphTable, decode_table, encode_table, table_hash
from .telemetry import TelemetryBatch, decode_telemetry_batch

__all__ = [
    "FINGERPRINT", "PROTOCOL_VERSION", "Frame", "FrameDecoder", "FrameError", "FingerprintMismatchError",
    "GraphTable", "ProtocolError", "ReplayGuard", "Status", "TelemetryBatch", "decode_table",
    "decode_telemetry_batch", "encode_frame", "encode_table", "generated", "open_radio", "seal", "table_hash",
]
