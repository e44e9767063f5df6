"""Write the schema's tables (constants, enums, flags, every message) into
protocol/SPEC.md between two marker lines, so the prose around them is
hand-written and the tables can never disagree with the schema."""
from __future__ import annotations

from schema_model import Message, Schema

BEGIN = "<!-- BEGIN GENERATED TABLES (protocol/gen/generate.py; do not edit by hand) -->"
END = "<!-- END GENERATED TABLES -->"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _wire(m: Message) -> str:
    if m.fixed:
        return f"{m.max_size} bytes"
    return f"{m.min_size}..{m.max_size} bytes"


def _fields(m: Message, o: list[str]) -> None:
    if not m.fields:
        o.append("No fields (empty payload).\n\n")
        return
    o.append("| offset | field | type | unit | meaning |\n|---|---|---|---|---|\n")
    off = 0
    fixed = True
    for f in m.fields:
        t = f.type
        spelled = t.spelled
        if t.kind in ("array", "var_bytes", "str"):
            spelled += f" (max {t.count}, {t.prefix} count)"
        where = str(off) if fixed else "…"
        o.append(f"| {where} | `{f.name}` | `{_cell(spelled)}` | {_cell(f.unit)} | {_cell(f.meaning)} |\n")
        if t.fixed and fixed:
            off += t.min_size
        else:
            fixed = False
    o.append("\n")


def tables(s: Schema) -> str:
    p = s.protocol
    o = [BEGIN, "\n\n"]
    o.append(f"Schema fingerprint: **0x{s.fingerprint:08X}**. Protocol version {p['version']}, radio version "
             f"{p['radio_version']}, maximum serial body {p['max_body']} bytes (payload at most "
             f"{s.max_serial_payload}), maximum radio frame {p['max_radio']} bytes (body at most {s.max_radio_body}).\n\n")
    o.append("### Constants\n\n| name | value | meaning |\n|---|---|---|\n")
    for name, value, meaning in s.constants:
        o.append(f"| `{name}` | {value} | {_cell(meaning)} |\n")
    o.append("\n### Enums\n\nAn enum field is stored as its `repr` integer; any unlisted value is rejected with `bad_field`.\n\n")
    for e in s.enums.values():
        o.append(f"#### `{e.name}` ({e.repr}): {_cell(e.meaning)}\n\n| value | name | meaning |\n|---|---|---|\n")
        for v in e.values:
            o.append(f"| {v.value} | `{v.name}` | {_cell(v.meaning)} |\n")
        o.append("\n")
    o.append("### Flags (u8 bit sets)\n\n")
    for fl in s.flags.values():
        o.append(f"#### `{fl.name}`: {_cell(fl.meaning)}\n\n| bit | mask | name | meaning |\n|---|---|---|---|\n")
        for b in fl.bits:
            o.append(f"| {b.bit} | 0x{1 << b.bit:02X} | `{b.name}` | {_cell(b.meaning)} |\n")
        o.append("\n")
    o.append("### Serial messages\n\nA request marked *idempotent* only reads, or sets a value to the one it carries (sent twice, the state is the same); a host may resend it after a lost "
             "reply. Any other request is sent once: after a timeout the host re-reads the state instead.\n\n"
             "| id | name | kind | reply | payload | meaning |\n|---|---|---|---|---|---|\n")
    for m in s.serial():
        kind = m.kind + (", idempotent" if m.idempotent else "")
        o.append(f"| 0x{m.id:02X} | [`{m.name}`](#msg-{m.name}) | {kind} | {m.reply or ''} | {_wire(m)} | "
                 f"{_cell(m.meaning)} |\n")
    o.append("\n")
    for m in s.serial():
        o.append(f"<a id=\"msg-{m.name}\"></a>\n#### 0x{m.id:02X} `{m.name}` ({m.kind}"
                 f"{', answered by ' + m.reply if m.reply else ''}; {_wire(m)})\n\n{m.meaning}\n\n")
        _fields(m, o)
    o.append("### Radio header\n\n")
    _fields(s.radio_header, o)
    o.append("### Radio bodies\n\n")
    for m in s.radio():
        o.append(f"#### kind {m.id} `{m.name}` ({_wire(m)})\n\n{m.meaning}\n\n")
        _fields(m, o)
    o.append("### Graph-table blob\n\nHeader (10 bytes):\n\n")
    _fields(s.table_header, o)
    o.append("Then `2*modules` base comparators (`u16` each, node order L0 R0 L1 R1 …), then `edge_count` edges:\n\n")
    _fields(s.table_edge, o)
    o.append(END)
    return "".join(o)


def splice(doc: str, s: Schema) -> str:
    if BEGIN not in doc or END not in doc:
        raise ValueError(f"SPEC.md lacks the marker lines {BEGIN!r} / {END!r}")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + tables(s) + tail
