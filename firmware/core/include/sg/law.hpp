// The one law (DESIGN.md):
//   cmp_i = clamp(base_i + sum_{j->i} w_ji * sin(theta_j - theta_i), 0, TOP)
//
// sin(theta_j - theta_i) = sin_j cos_i - cos_j sin_i, so each node's sine and
// cosine are computed once per tick and every edge costs two multiply-adds:
//   A_i = sum w_ji sin_j,  B_i = sum w_ji cos_j,  cmp_i = base_i + cos_i A_i - sin_i B_i.
// All arithmetic is single precision in a fixed order with the core's own
// sine, so the host build and the chip produce the same bits.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/graph_table.hpp"

namespace sg {

/// Per-node sine and cosine of the latest angle. A node whose angle is not
/// known yet has sin = cos = 0, so it pulls on nobody.
struct PhaseVectors {
  float sin_v[kMaxNodes];
  float cos_v[kMaxNodes];
};

/// An edge that is not part of the table (a learned link's direction).
struct ExtraEdge {
  uint8_t src;
  uint8_t dst;
  float weight;
};

/// Converts base + coupling to a comparator: rounds, clamps to 0..TOP, and
/// maps a non-finite value (never expected) to the base.
uint16_t to_comparator(float value, uint16_t base);

/// Runs the law for nodes 0..table.nodes()-1 into cmp_out. Nodes with
/// hold_base[i] != 0 (deactivated or missing module) get their base instead.
/// Extra edges naming nodes outside the table are ignored.
void compute_law(const GraphTable& table, const PhaseVectors& phase, const ExtraEdge* extra, size_t extra_count,
                 const uint8_t* hold_base, uint16_t* cmp_out);

}  // namespace sg
