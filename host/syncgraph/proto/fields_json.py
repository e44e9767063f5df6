"""Messages <-> JSON-friendly dicts, as used by protocol/vectors/*.json and logs.

enum fields are their schema names ("start"), bytes fields lowercase hex,
arrays lists, str fields text, numbers numbers (f32 values are exact doubles).
"""
from __future__ import annotations

from typing import Any

from . import generated as g
from .errors import ProtocolError
from .generated import Status


def to_fields(msg: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, spelled in type(msg).FIELD_TYPES.items():
        v = getattr(msg, name)
        if spelled in g.ENUMS:
            out[name] = g.ENUMS[spelled](v).name
        elif spelled.startswith("bytes"):
            out[name] = bytes(v).hex()
        elif spelled.endswith("[]"):
            out[name] = list(v)
        else:
            out[name] = v
    return out


def from_fields(cls: type, fields: dict[str, Any]) -> Any:
    extra = set(fields) - set(cls.FIELD_TYPES)
    if extra:
        raise ProtocolError(Status.bad_field, f"{cls.NAME}: unknown fields {sorted(extra)}")
    kw: dict[str, Any] = {}
    for name, spelled in cls.FIELD_TYPES.items():
        if name not in fields:
            continue
        v = fields[name]
        if spelled in g.ENUMS:
            enum = g.ENUMS[spelled]
            try:
                kw[name] = enum[v] if isinstance(v, str) else enum(v)
            except (KeyError, ValueError):
                raise ProtocolError(Status.bad_field, f"{cls.NAME}.{name}: {v!r} is not a {enum.__name__}") from None
        elif spelled.startswith("bytes"):
            kw[name] = bytes.fromhex(v)
        elif spelled.endswith("[]"):
            kw[name] = tuple(v)
        else:
            kw[name] = v
    return cls(**kw)
