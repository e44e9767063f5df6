// libFuzzer target: the graph-table parser (validate_table), the compiler
// (GraphTable::compile) and the law over a compiled table. Owner: reliability.
// Input byte 0 picks a mode:
//   even: the rest is a raw blob;
//   odd:  the harness writes a header whose length matches the rest (modules
//         from byte 1, edge_count from the remaining length), so the fuzzer
//         reaches the base and edge rules instead of stopping at the length.
// Invariants: validation never reads out of bounds (ASan), an accepted table
// compiles to rows that cover exactly its edges with sources inside the
// table, the law never leaves 0..TOP, and validation is deterministic.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_common.hpp"
#include "sg/crc32c.hpp"
#include "sg/graph_table.hpp"
#include "sg/law.hpp"

using namespace sg;

namespace {
// Static: these are large (the blob alone is ~50 kB) and libFuzzer runs one input at a time.
uint8_t g_blob[kMaxTableBlob + 64];
EdgeSeen g_seen;
GraphTable g_table;
PhaseVectors g_phase;
uint16_t g_cmp[kMaxNodes];
uint8_t g_hold[kMaxNodes];
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  size_t len = 0;
  if ((data[0] & 1) == 0) {
    len = size - 1 > sizeof g_blob ? sizeof g_blob : size - 1;
    std::memcpy(g_blob, data + 1, len);
  } else {
    if (size < 2) return 0;
    const uint8_t modules = static_cast<uint8_t>(data[1] % (kMaxModules + 1));
    const size_t bases = 4u * modules;
    size_t rest = size - 2;
    if (rest < bases) return 0;
    size_t edges = (rest - bases) / kTableEdgeBytes;
    if (edges > kMaxEdges) edges = kMaxEdges;
    g_blob[0] = proto::kTableFormat;
    g_blob[1] = modules;
    g_blob[2] = g_blob[3] = 0;
    const uint32_t tick = 75000;
    std::memcpy(g_blob + 4, &tick, 4);
    g_blob[8] = static_cast<uint8_t>(edges);
    g_blob[9] = static_cast<uint8_t>(edges >> 8);
    len = kTableHeaderBytes + bases + kTableEdgeBytes * edges;
    std::memcpy(g_blob + kTableHeaderBytes, data + 2, len - kTableHeaderBytes);
  }
  TableInfo info;
  TableError err;
  const Status st = validate_table(g_blob, len, &g_seen, &info, &err);
  TableInfo info2;
  TableError err2;
  FUZZ_ASSERT(validate_table(g_blob, len, &g_seen, &info2, &err2) == st);  // deterministic
  if (st != Status::ok) {
    FUZZ_ASSERT(err.status == st && err.reason != nullptr && err.reason[0] != '\0');
    return 0;
  }
  FUZZ_ASSERT(info.hash == crc32c(g_blob, len));
  FUZZ_ASSERT(info.modules <= kMaxModules && info.edge_count <= kMaxEdges);
  g_table.compile(g_blob, len, info);
  const size_t nodes = g_table.nodes();
  const uint16_t* row = g_table.row_begin();
  FUZZ_ASSERT(row[0] == 0 && row[kMaxNodes] == info.edge_count);
  for (size_t i = 0; i < kMaxNodes; ++i) FUZZ_ASSERT(row[i] <= row[i + 1]);
  for (size_t i = nodes; i < kMaxNodes; ++i) FUZZ_ASSERT(row[i] == row[i + 1]);  // no edge into a node outside
  for (size_t e = 0; e < info.edge_count; ++e) FUZZ_ASSERT(g_table.src()[e] < nodes && std::isfinite(g_table.weight()[e]));
  for (size_t i = 0; i < nodes; ++i) FUZZ_ASSERT(g_table.base(i) <= kTop);
  // the law on this table, phases taken from the input bytes
  for (size_t i = 0; i < kMaxNodes; ++i) {
    const float a = static_cast<float>(data[(i * 7) % size]) * 0.0245f;
    g_phase.sin_v[i] = std::sin(a);
    g_phase.cos_v[i] = std::cos(a);
    g_hold[i] = static_cast<uint8_t>(data[(i * 13) % size] & 1);
  }
  compute_law(g_table, g_phase, nullptr, 0, g_hold, g_cmp);
  for (size_t i = 0; i < nodes; ++i) FUZZ_ASSERT(g_cmp[i] <= kTop);
  return 0;
}
