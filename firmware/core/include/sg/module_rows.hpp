// A module's rows of a graph table (distributed mode): the edges into its two
// nodes and their bases, which is all a module needs of the table to run the
// law for its own legs.
//
// The gateway cuts them out of its compiled GraphTable (rows_of) in the
// table's own edge order, so a module's sums run over the same edges in the
// same order as the centralized law's and give the same bits; it sends them
// as radio_rows parts (rows_part). A module stages the parts (RowsStage) and
// only a complete, verified staging can become its active rows: nothing is
// half applied, and a bad part drops the staging, never the active rows.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/graph_table.hpp"
#include "sg/law.hpp"
#include "sg/proto/messages.hpp"
#include "sg/proto/status.hpp"

namespace sg {

/// Edges one module's two rows can hold: every other node into each leg.
inline constexpr size_t kMaxRowEdges = 2 * (kMaxNodes - 1);
/// Bit of radio_rows.src saying the edge enters the right leg.
inline constexpr uint8_t kRowsRightBit = 0x80;

struct ModuleRows {
  uint32_t table_hash = 0;  ///< 0: no rows
  uint8_t module = 0;
  uint8_t modules = 0;
  uint32_t tick_period_us = 0;
  uint16_t base[2] = {};
  uint16_t row_begin[3] = {};  ///< left row: [0], [1]); right row: [1], [2])
  uint8_t src[kMaxRowEdges] = {};
  float weight[kMaxRowEdges] = {};

  size_t edges() const { return row_begin[2]; }
  /// CRC-32C of base_left | base_right | (src with the side bit | weight)*.
  uint32_t crc() const;
  /// Whether module `other` owns a source node of these rows.
  bool has_in_neighbour(size_t other) const;
};

/// Module m's rows of a validated table blob (its nodes 2m, 2m+1), edges in
/// blob order, which is GraphTable's compiled order within a row (a stable
/// sort by destination). tick_period_us: the period the collective runs (the
/// table's, or the current one when the table keeps it).
void rows_of(const TableBlob& blob, size_t m, uint32_t tick_period_us, ModuleRows* out);

/// Number of radio_rows parts the rows take (at least 1).
size_t rows_parts(const ModuleRows& rows);
/// Part k of the rows as a radio_rows frame body.
void rows_part(const ModuleRows& rows, size_t k, proto::RadioRows* out);

/// The law for one module's two legs: comparators into cmp[0..1] from the
/// per-node phase vectors (only the rows' sources and the module's own
/// nodes are read; an unknown node has sin = cos = 0).
void compute_rows(const ModuleRows& rows, const PhaseVectors& phase, uint16_t cmp[2]);

/// Staging of the parts of one module's rows.
class RowsStage {
 public:
  /// Takes a part addressed to module `self`. ok when taken (complete() may
  /// then be true); bad_field / bad_length / table_bad_node / table_bad_weight
  /// / table_hash_mismatch when the part is refused, and the staging is dropped.
  [[nodiscard]] Status take(const proto::RadioRows& part, uint8_t self);
  /// The last part arrived and the CRC verified.
  bool complete() const { return complete_; }
  uint32_t table_hash() const { return rows_.table_hash; }
  /// Hash of complete rows, 0 otherwise (what phase reports call staged_hash).
  uint32_t staged_hash() const { return complete_ ? rows_.table_hash : 0; }
  const ModuleRows& rows() const { return rows_; }
  void drop();

 private:
  ModuleRows rows_;
  uint32_t rows_crc_ = 0;
  uint16_t edge_total_ = 0;
  uint8_t parts_ = 0;
  uint8_t next_part_ = 0;
  bool complete_ = false;
};

}  // namespace sg
