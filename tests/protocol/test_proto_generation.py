"""The generated files are current, and a schema change without regenerating fails."""
from __future__ import annotations

import subprocess
import sys

import pytest
from proto_helpers import ROOT

from syncgraph.proto import generated as g

GEN = ROOT / "protocol" / "gen" / "generate.py"
SCHEMA = ROOT / "protocol" / "schema.toml"
sys.path.insert(0, str(GEN.parent))
import schema_model  # noqa: E402


def _msg(raw: dict, name: str) -> dict:
    return next(m for m in raw["message"] if m["name"] == name)


def _check(*extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(GEN), "--check", *extra], capture_output=True, text=True, cwd=ROOT)


def test_generated_files_are_current():
    r = _check()
    assert r.returncode == 0, r.stderr


def test_changed_schema_makes_check_fail(tmp_path):
    text = SCHEMA.read_text(encoding="utf-8")
    assert 'MAX_CHUNK = { value = 1024' in text
    mutated = tmp_path / "schema.toml"
    mutated.write_text(text.replace('MAX_CHUNK = { value = 1024', 'MAX_CHUNK = { value = 1000'), encoding="utf-8")
    r = _check("--schema", str(mutated), "--no-vectors")
    assert r.returncode == 1
    assert "firmware/core/include/sg/proto/messages.hpp" in r.stderr
    assert "host/syncgraph/proto/generated.py" in r.stderr


def test_new_message_makes_check_fail(tmp_path):
    mutated = tmp_path / "schema.toml"
    mutated.write_text(SCHEMA.read_text(encoding="utf-8") + '\n[[message]]\nname = "extra"\nid = 0x7E\n'
                       'link = "serial"\nkind = "request"\nmeaning = "x"\nfields = []\n', encoding="utf-8")
    r = _check("--schema", str(mutated), "--no-vectors")
    assert r.returncode == 1 and "generated.py" in r.stderr


def test_fingerprint_ignores_meanings_but_not_wire_facts():
    raw = schema_model.tomllib.loads(SCHEMA.read_text(encoding="utf-8"))
    base = schema_model.build(raw).fingerprint
    assert base == g.FINGERPRINT
    raw["message"][0]["meaning"] = "reworded"
    assert schema_model.build(raw).fingerprint == base
    raw["message"][0]["fields"][0]["type"] = "u16"
    assert schema_model.build(raw).fingerprint != base


@pytest.mark.parametrize("edit, error", [
    (lambda r: r["message"][1].__setitem__("id", r["message"][0]["id"]), "duplicate serial message id"),
    (lambda r: r["message"][0]["fields"].append({"name": "x", "type": "u24"}), "unknown type"),
    (lambda r: r["message"][0]["fields"].append({"name": "class", "type": "u8"}), "keyword"),
    (lambda r: r["protocol"].__setitem__("max_body", 200), "max_body allows"),
    (lambda r: _msg(r, "telemetry").__setitem__("idempotent", True), "only a serial request can be idempotent"),
    (lambda r: _msg(r, "hello").__setitem__("idempotent", "yes"), "idempotent must be true or false"),
    (lambda r: r["enums"]["stat"]["values"][-1].__setitem__("value", 40), "without gaps"),
    (lambda r: (lambda values, n: values.extend([{"name": f"extra_{i}", "value": n + i} for i in range(40)]))(
        r["enums"]["stat"]["values"], len(r["enums"]["stat"]["values"])), "counters holds 32"),
])
def test_schema_rules_are_enforced(edit, error):
    raw = schema_model.tomllib.loads(SCHEMA.read_text(encoding="utf-8"))
    edit(raw)
    with pytest.raises(schema_model.SchemaError, match=error):
        schema_model.build(raw)


def test_generated_facts_follow_the_schema():
    schema = schema_model.load(SCHEMA)
    assert g.IDEMPOTENT_REQUESTS == {m.name for m in schema.serial() if m.idempotent}
    assert {"hello", "get_stats", "table_read"} <= g.IDEMPOTENT_REQUESTS
    assert not {"table_chunk", "table_commit", "run_control"} & g.IDEMPOTENT_REQUESTS  # these change state
    assert all(g.MESSAGES_BY_NAME[n].KIND == "request" for n in g.IDEMPOTENT_REQUESTS)
    assert g.STAT_COUNT == len(g.Stat) == max(g.Stat) + 1
    # A table_chunk with empty data, framed: header (version, msg_id, seq) + offset + count + crc.
    assert g.TableChunk.MIN_BODY == 4 + 4 + 2 + 4
    assert g.SERIAL_HEADER_SIZE + len(g.TableChunk(offset=0, data=b"").encode()) + g.CRC_SIZE == g.TableChunk.MIN_BODY
    assert g.Log.FIELD_TYPES["level"] == "log_level" and g.Log(level=g.LogLevel.error, text="x").encode()[0] == 3
