// Graph-table validation and compilation. Validation walks the blob once and
// stops at the first broken rule, so the reported index is the first
// offending item; compilation is a counting sort by destination that keeps
// the blob's order within each row (the fixed summation order of the law).
#include "sg/graph_table.hpp"

#include "sg/bytes.hpp"
#include "sg/crc32c.hpp"
#include "sg/fast_math.hpp"

namespace sg {
namespace {

// Header field offsets ([blob.graph_table]).
constexpr size_t kOffFormat = 0;
constexpr size_t kOffModules = 1;
constexpr size_t kOffReserved = 2;
constexpr size_t kOffTick = 4;
constexpr size_t kOffEdgeCount = 8;
static_assert(kTableHeaderBytes == 10, "graph-table header layout changed: update the offsets");
static_assert(kTableEdgeBytes == 6, "graph-table edge layout changed: update the parser");

Status fail(TableError* err, Status s, uint16_t detail, const char* reason) {
  err->status = s;
  err->detail = detail;
  err->reason = reason;
  return s;
}

}  // namespace

Status validate_table(const uint8_t* blob, size_t len, EdgeSeen* scratch, TableInfo* info, TableError* err) {
  *err = TableError{};
  if (blob == nullptr || len < kTableHeaderBytes) {
    return fail(err, Status::table_bad_format, kNoDetail, "blob shorter than the table header");
  }
  if (blob[kOffFormat] != proto::kTableFormat) {
    return fail(err, Status::table_bad_format, kOffFormat, "unknown table format byte");
  }
  const uint8_t modules = blob[kOffModules];
  if (modules > kMaxModules) {
    return fail(err, Status::table_capacity, kOffModules, "more modules than this device drives");
  }
  if (load_u16(blob + kOffReserved) != 0) {
    return fail(err, Status::table_bad_format, kOffReserved, "reserved header field is not 0");
  }
  const uint32_t tick_us = load_u32(blob + kOffTick);
  if (tick_us != 0 && (tick_us < proto::kTickMinUs || tick_us > proto::kTickMaxUs)) {
    return fail(err, Status::bad_tick_period, kOffTick, "table tick outside TICK_MIN_US..TICK_MAX_US");
  }
  const uint16_t edge_count = load_u16(blob + kOffEdgeCount);
  if (edge_count > kMaxEdges) {
    return fail(err, Status::table_capacity, kOffEdgeCount, "more edges than this device holds");
  }
  const size_t nodes = 2u * modules;
  const size_t expect = kTableHeaderBytes + 2u * nodes + kTableEdgeBytes * static_cast<size_t>(edge_count);
  if (len != expect) {
    return fail(err, Status::table_bad_format, kNoDetail, "blob length does not match modules and edge_count");
  }
  const uint8_t* bases = blob + kTableHeaderBytes;
  for (size_t i = 0; i < nodes; ++i) {
    if (load_u16(bases + 2 * i) > kTop) {
      return fail(err, Status::table_bad_comparator, static_cast<uint16_t>(i), "base comparator above TOP");
    }
  }
  fill_bytes(scratch->bits, 0, sizeof scratch->bits);
  const uint8_t* e = bases + 2u * nodes;
  for (size_t k = 0; k < edge_count; ++k, e += kTableEdgeBytes) {
    const uint8_t src = e[0];
    const uint8_t dst = e[1];
    const float w = load_f32(e + 2);
    const uint16_t idx = static_cast<uint16_t>(k);
    if (src >= nodes || dst >= nodes) {
      return fail(err, Status::table_bad_node, idx, "edge names a node outside the table");
    }
    if (src == dst) return fail(err, Status::table_self_loop, idx, "edge from a node to itself");
    if (!is_finite(w) || abs_f(w) > static_cast<float>(proto::kMaxAbsWeight)) {
      return fail(err, Status::table_bad_weight, idx, "weight not finite or above MAX_ABS_WEIGHT");
    }
    const size_t bit = static_cast<size_t>(src) * kMaxNodes + dst;
    uint32_t& word = scratch->bits[bit / 32];
    const uint32_t mask = 1u << (bit % 32);
    if (word & mask) return fail(err, Status::table_duplicate_edge, idx, "the same (src, dst) edge twice");
    word |= mask;
  }
  info->modules = modules;
  info->tick_period_us = tick_us;
  info->edge_count = edge_count;
  info->hash = crc32c(blob, len);
  return Status::ok;
}

void GraphTable::clear() {
  modules_ = 0;
  edge_count_ = 0;
  hash_ = 0;
  fill_bytes(row_begin_, 0, sizeof row_begin_);
}

void GraphTable::compile(const uint8_t* blob, size_t len, const TableInfo& info) {
  (void)len;
  modules_ = info.modules;
  edge_count_ = info.edge_count;
  hash_ = info.hash;
  const size_t nodes = 2u * modules_;
  const uint8_t* bases = blob + kTableHeaderBytes;
  for (size_t i = 0; i < kMaxNodes; ++i) base_[i] = i < nodes ? load_u16(bases + 2 * i) : 0;
  const uint8_t* edges = bases + 2u * nodes;
  // Counting sort by destination: count, prefix sums, then place in blob order.
  uint16_t fill[kMaxNodes + 1] = {};
  for (size_t k = 0; k < edge_count_; ++k) ++fill[edges[k * kTableEdgeBytes + 1] + 1];
  row_begin_[0] = 0;
  for (size_t i = 0; i < kMaxNodes; ++i) row_begin_[i + 1] = static_cast<uint16_t>(row_begin_[i] + fill[i + 1]);
  for (size_t i = 0; i <= kMaxNodes; ++i) fill[i] = row_begin_[i];
  for (size_t k = 0; k < edge_count_; ++k) {
    const uint8_t* e = edges + k * kTableEdgeBytes;
    const uint16_t at = fill[e[1]]++;
    src_[at] = e[0];
    weight_[at] = load_f32(e + 2);
  }
}

}  // namespace sg
