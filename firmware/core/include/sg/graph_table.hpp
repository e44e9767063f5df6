// Graph tables: the blob the host pushes (validated byte by byte) and the
// compiled form the law reads every tick.
//
// Blob layout ([blob.graph_table], little-endian):
//   header { format u8, modules u8, reserved u16, tick_period_us u32, edge_count u16 }
//   bases  u16[2 * modules]                       (node = 2 * module + side)
//   edges  { src u8, dst u8, weight f32 }[edge_count]
//
// Validation reports the first broken rule as a Status plus `detail`:
//   header fields -> byte offset of the field, bases -> node index,
//   edges -> edge index, whole-blob length problems -> 0xFFFF.
// The compiled GraphTable sorts edges by destination (compressed rows) so the
// law is one pass over the edges in a fixed order; that order is the same on
// every platform, which keeps results bit-identical between host and chip.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/proto/status.hpp"

namespace sg {

/// Header facts of a validated blob.
struct TableInfo {
  uint8_t modules = 0;
  uint32_t tick_period_us = 0;  ///< 0 keeps the current tick
  uint16_t edge_count = 0;
  uint32_t hash = 0;  ///< CRC-32C of the whole blob
};

/// Why a blob was rejected.
struct TableError {
  Status status = Status::ok;
  uint16_t detail = kNoDetail;
  const char* reason = "";  ///< static text, short enough for a NACK
};

/// Scratch for duplicate-edge detection (one bit per (src, dst) pair). Kept
/// by the caller so that validation needs no large stack frame.
struct EdgeSeen {
  uint32_t bits[kMaxNodes * kMaxNodes / 32];
};

/// Checks every rule of the blob format. On success fills *info and returns
/// ok; otherwise returns the specific Status and fills *err. Never reads
/// outside blob[0..len).
[[nodiscard]] Status validate_table(const uint8_t* blob, size_t len, EdgeSeen* scratch, TableInfo* info,
                                    TableError* err);

/// A blob buffer big enough for the largest table this device holds.
struct TableBlob {
  uint8_t bytes[kMaxTableBlob];
  size_t len = 0;
  TableInfo info;
};

/// Compiled table: bases and edges in compressed rows by destination.
class GraphTable {
 public:
  /// Empties the table (no modules, no edges).
  void clear();
  /// Builds the compiled form from a blob that validate_table accepted.
  void compile(const uint8_t* blob, size_t len, const TableInfo& info);

  uint8_t modules() const { return modules_; }
  uint16_t nodes() const { return static_cast<uint16_t>(2u * modules_); }
  uint16_t edges() const { return edge_count_; }
  uint32_t hash() const { return hash_; }
  uint16_t base(size_t node) const { return node < nodes() ? base_[node] : 0; }

  /// Edges into node i are row_begin()[i] .. row_begin()[i + 1] - 1.
  const uint16_t* row_begin() const { return row_begin_; }
  const uint8_t* src() const { return src_; }
  const float* weight() const { return weight_; }

 private:
  uint8_t modules_ = 0;
  uint16_t edge_count_ = 0;
  uint32_t hash_ = 0;
  uint16_t base_[kMaxNodes] = {};
  uint16_t row_begin_[kMaxNodes + 1] = {};
  uint8_t src_[kMaxEdges] = {};
  float weight_[kMaxEdges] = {};
};

}  // namespace sg
