"""The host's table validator against protocol/vectors/tables.json.

The device validates the same blobs in tests/protocol/test_table_vectors.cpp;
both must reach the verdict written in the file, so the host refuses exactly
the tables a device would refuse, with the same status and item.
"""
from __future__ import annotations

import pytest
from proto_helpers import load

from syncgraph.proto.errors import ProtocolError
from syncgraph.proto.table_blob import decode_table, encode_table, table_hash

TABLES = load("tables.json")


def test_the_set_covers_every_table_status():
    statuses = {v["status"] for v in TABLES["invalid"]}
    assert statuses >= {"table_bad_format", "table_capacity", "bad_tick_period", "table_bad_comparator",
                        "table_bad_node", "table_self_loop", "table_bad_weight", "table_duplicate_edge"}


@pytest.mark.parametrize("v", TABLES["valid"], ids=lambda v: v["name"])
def test_valid_table_encodes_to_its_blob_and_decodes_to_its_fields(v):
    edges = [tuple(e) for e in v["edges"]]
    blob = encode_table(v["modules"], v["tick_period_us"], v["bases"], edges)
    assert blob.hex() == v["blob"]
    assert table_hash(blob) == v["hash"]
    t = decode_table(bytes.fromhex(v["blob"]))
    assert (t.modules, t.tick_period_us) == (v["modules"], v["tick_period_us"])
    assert list(t.bases) == v["bases"]
    assert [list(e) for e in t.edges] == v["edges"]


@pytest.mark.parametrize("v", TABLES["invalid"], ids=lambda v: v["name"])
def test_invalid_table_is_refused_with_its_status_and_item(v):
    with pytest.raises(ProtocolError) as err:
        decode_table(bytes.fromhex(v["blob"]))
    assert err.value.status.name == v["status"]
    assert err.value.detail == v["detail"]
