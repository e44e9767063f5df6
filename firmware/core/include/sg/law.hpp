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

/// One node's coupling sums over its row: edges [begin, end) of src/weight,
/// in that order. The centralized law (compute_law) and a module's own tick
/// in distributed mode both go through this, so the same inputs give the
/// same bits whichever way they were gathered.
struct RowSums {
  float a;  ///< sum w_ji sin_j
  float b;  ///< sum w_ji cos_j
};
inline RowSums row_sums(const uint8_t* src, const float* weight, size_t begin, size_t end, const float* sin_v,
                        const float* cos_v) {
  float a = 0.0f;
  float b = 0.0f;
  for (size_t e = begin; e < end; ++e) {
    const uint8_t j = src[e];
    a += weight[e] * sin_v[j];
    b += weight[e] * cos_v[j];
  }
  return {a, b};
}

/// The law's last step for one node: base + cos_i A - sin_i B, rounded and
/// clamped to 0..TOP (to_comparator).
inline uint16_t row_comparator(uint16_t base, float sin_i, float cos_i, const RowSums& sums) {
  const float coupling = cos_i * sums.a - sin_i * sums.b;
  return to_comparator(static_cast<float>(base) + coupling, base);
}

/// Runs the law for nodes 0..table.nodes()-1 into cmp_out. Nodes with
/// hold_base[i] != 0 (deactivated or missing module) get their base instead.
/// Extra edges naming nodes outside the table are ignored.
void compute_law(const GraphTable& table, const PhaseVectors& phase, const ExtraEdge* extra, size_t extra_count,
                 const uint8_t* hold_base, uint16_t* cmp_out);

}  // namespace sg
