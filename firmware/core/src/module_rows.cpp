// A module's rows: cut out of the table, sent in parts, staged and verified
// (see module_rows.hpp).
#include "sg/module_rows.hpp"

#include "sg/bytes.hpp"
#include "sg/crc32c.hpp"
#include "sg/fast_math.hpp"

namespace sg {

uint32_t ModuleRows::crc() const {
  Crc32c c;
  uint8_t b[5];
  store_u16(b, base[0]);
  store_u16(b + 2, base[1]);
  c.update(b, 4);
  for (size_t e = 0; e < edges(); ++e) {
    b[0] = static_cast<uint8_t>(src[e] | (e >= row_begin[1] ? kRowsRightBit : 0));
    store_f32(b + 1, weight[e]);
    c.update(b, 5);
  }
  return c.value();
}

bool ModuleRows::has_in_neighbour(size_t other) const {
  if (other == module) return false;
  for (size_t e = 0; e < edges(); ++e) {
    if (src[e] / 2 == other) return true;
  }
  return false;
}

void rows_of(const TableBlob& blob, size_t m, uint32_t tick_period_us, ModuleRows* out) {
  const TableInfo& info = blob.info;
  out->table_hash = info.hash;
  out->module = static_cast<uint8_t>(m);
  out->modules = info.modules;
  out->tick_period_us = tick_period_us;
  const size_t nodes = 2u * info.modules;
  const uint8_t* bases = blob.bytes + kTableHeaderBytes;
  const uint8_t* edges = bases + 2u * nodes;
  size_t n = 0;
  out->row_begin[0] = 0;
  for (size_t side = 0; side < 2; ++side) {
    const size_t node = 2 * m + side;
    out->base[side] = node < nodes ? load_u16(bases + 2 * node) : 0;
    for (size_t k = 0; k < info.edge_count && n < kMaxRowEdges && node < nodes; ++k) {
      const uint8_t* e = edges + k * kTableEdgeBytes;
      if (e[1] != node) continue;
      out->src[n] = e[0];
      out->weight[n] = load_f32(e + 2);
      ++n;
    }
    out->row_begin[side + 1] = static_cast<uint16_t>(n);
  }
}

size_t rows_parts(const ModuleRows& rows) {
  const size_t per = proto::kRowsPerFrame;
  const size_t p = (rows.edges() + per - 1) / per;
  return p == 0 ? 1 : p;
}

void rows_part(const ModuleRows& rows, size_t k, proto::RadioRows* out) {
  out->target = rows.module;
  out->table_hash = rows.table_hash;
  out->rows_crc = rows.crc();
  out->modules = rows.modules;
  out->tick_period_us = rows.tick_period_us;
  out->base_left = rows.base[0];
  out->base_right = rows.base[1];
  out->edge_total = static_cast<uint16_t>(rows.edges());
  out->part = static_cast<uint8_t>(k);
  out->parts = static_cast<uint8_t>(rows_parts(rows));
  const size_t first = k * proto::kRowsPerFrame;
  size_t n = 0;
  for (size_t e = first; e < rows.edges() && n < proto::kRowsPerFrame; ++e, ++n) {
    out->src.data[n] = static_cast<uint8_t>(rows.src[e] | (e >= rows.row_begin[1] ? kRowsRightBit : 0));
    out->weight.data[n] = rows.weight[e];
  }
  out->src.size = n;
  out->weight.size = n;
}

void compute_rows(const ModuleRows& rows, const PhaseVectors& phase, uint16_t cmp[2]) {
  for (size_t side = 0; side < 2; ++side) {
    const size_t node = 2u * rows.module + side;
    const RowSums s = row_sums(rows.src, rows.weight, rows.row_begin[side], rows.row_begin[side + 1], phase.sin_v,
                               phase.cos_v);
    cmp[side] = row_comparator(rows.base[side], phase.sin_v[node], phase.cos_v[node], s);
  }
}

void RowsStage::drop() {
  rows_.table_hash = 0;
  rows_.row_begin[0] = rows_.row_begin[1] = rows_.row_begin[2] = 0;
  rows_crc_ = 0;
  edge_total_ = 0;
  parts_ = 0;
  next_part_ = 0;
  complete_ = false;
}

Status RowsStage::take(const proto::RadioRows& p, uint8_t self) {
  // A part of another table (or a fresh part 0) starts the staging again:
  // the newest push wins, as a new table_begin does on the serial link.
  if (p.part == 0 || p.table_hash != rows_.table_hash) {
    drop();
    if (p.part != 0) return Status::table_bad_offset;  // joined mid-way: wait for the next round
  }
  if (complete_) return Status::ok;  // a repeat of rows already verified
  const bool header_ok = p.target == self && p.table_hash != 0 && p.modules > self &&
                         static_cast<size_t>(p.modules) * 2 <= kMaxNodes && p.parts > 0 &&
                         p.part < p.parts && p.edge_total <= kMaxRowEdges && p.src.size == p.weight.size &&
                         p.base_left <= kTop && p.base_right <= kTop &&
                         (p.tick_period_us == 0 ||
                          (p.tick_period_us >= proto::kTickMinUs && p.tick_period_us <= proto::kTickMaxUs));
  const bool same_as_first = p.part == 0 || (p.rows_crc == rows_crc_ && p.edge_total == edge_total_ &&
                                             p.parts == parts_ && p.modules == rows_.modules &&
                                             p.base_left == rows_.base[0] && p.base_right == rows_.base[1] &&
                                             p.tick_period_us == rows_.tick_period_us);
  if (!header_ok || !same_as_first) {
    drop();
    return Status::bad_field;
  }
  if (p.part != next_part_) return Status::table_bad_offset;  // a lost part: wait for the next round
  if (p.part == 0) {
    rows_.table_hash = p.table_hash;
    rows_.module = self;
    rows_.modules = p.modules;
    rows_.tick_period_us = p.tick_period_us;
    rows_.base[0] = p.base_left;
    rows_.base[1] = p.base_right;
    rows_crc_ = p.rows_crc;
    edge_total_ = p.edge_total;
    parts_ = p.parts;
  }
  size_t n = rows_.row_begin[2];
  if (n + p.src.size > edge_total_) {
    drop();
    return Status::bad_length;
  }
  const size_t nodes = 2u * rows_.modules;
  for (size_t k = 0; k < p.src.size; ++k) {
    const uint8_t s = p.src.data[k];
    const bool right = (s & kRowsRightBit) != 0;
    const uint8_t node = static_cast<uint8_t>(s & ~kRowsRightBit);
    const float w = p.weight.data[k];
    const size_t dst = 2u * self + (right ? 1u : 0u);
    if (node >= nodes || node == dst) {
      drop();
      return Status::table_bad_node;
    }
    if (!is_finite(w) || w > static_cast<float>(proto::kMaxAbsWeight) ||
        w < -static_cast<float>(proto::kMaxAbsWeight)) {
      drop();
      return Status::table_bad_weight;
    }
    // Left row first: a left edge after a right one breaks the table's order.
    if (!right && rows_.row_begin[1] != n) {
      drop();
      return Status::bad_field;
    }
    rows_.src[n] = node;
    rows_.weight[n] = w;
    ++n;
    if (!right) rows_.row_begin[1] = static_cast<uint16_t>(n);
  }
  rows_.row_begin[2] = static_cast<uint16_t>(n);
  ++next_part_;
  if (next_part_ < parts_) return Status::ok;
  if (n != edge_total_ || rows_.crc() != rows_crc_) {
    drop();
    return Status::table_hash_mismatch;
  }
  complete_ = true;
  return Status::ok;
}

}  // namespace sg
