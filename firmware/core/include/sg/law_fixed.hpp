// The one law in integer arithmetic, for chips without an FPU (the ESP32-C6's
// rv32imac core turns every float operation into a library call).
//
//   cmp_i = clamp(base_i + cos_i * A_i - sin_i * B_i, 0, TOP),
//   A_i = sum w_ji sin_j,  B_i = sum w_ji cos_j   (the float law's algebra)
//
// sin and cos are Q14 (1.0 = 16384) from a quarter-wave table with linear
// interpolation (|error| < 4e-5). Weights are quantized once per table to
// Q(F): F is the largest fraction width (at most 20) for which every node's
// sum of |w| * 2^F * 2^14 stays below 2^30, so the per-edge accumulation runs
// in int32 with no overflow check; the final per-node products and the
// rounding run in int64. Everything per tick is integer, so host and chip
// produce the same bits by construction. Rounding matches the float law
// (half up, clamp to 0..TOP); the two agree to one comparator count when
// weights are of the paper's size (per-node sum of |w| up to ~4000: F >= 5).
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/graph_table.hpp"
#include "sg/law.hpp"
#include "sg/order.hpp"

namespace sg {

inline constexpr int32_t kQ14One = 16384;
inline constexpr int kCordicSteps = 24;  ///< atan2 to within 2^-24 rad (far below one ANGLE_COUNT)

struct SinCosQ14 {
  int16_t s;
  int16_t c;
};

/// sin and cos of an angle in ANGLE_COUNTS (65536 per turn), Q14.
SinCosQ14 sincos_q14(uint16_t counts);

/// Per-node sine and cosine in Q14; a node whose angle is unknown has both
/// at 0, so it pulls on nobody (as in PhaseVectors). Each node's sin and cos
/// side by side: the edge loop finds both at one
/// address (on a core without scaled-index loads that is one add per edge).
struct FixedPhase {
  SinCosQ14 v[kMaxNodes];
};

/// An extra (learned) edge with its weight quantized like the table's.
struct FixedExtraEdge {
  uint8_t src;
  uint8_t dst;
  int32_t weight_q;
};

/// The table's weights quantized for the integer law, with their scale.
class FixedLaw {
 public:
  static constexpr int kMaxFractionBits = 20;
  static constexpr int kMinFractionBits = -10;

  /// Quantizes the table's weights. extra_abs_bound is an upper bound of the
  /// sum of |weight| of the extra (learned) edges that may enter one node;
  /// it is reserved in the scale so that extra edges never overflow.
  void prepare(const GraphTable& table, float extra_abs_bound);

  /// Quantizes extra edges with this table's scale into out (cap entries);
  /// a weight beyond the bound given to prepare() is clamped to it. Returns
  /// how many were written.
  size_t quantize_extras(const ExtraEdge* extra, size_t count, FixedExtraEdge* out, size_t cap) const;

  /// The law for nodes 0..table.nodes()-1 into cmp_out (table: the one
  /// prepare() saw). Nodes with hold_base[i] != 0 get their base; extra
  /// edges naming nodes outside the table are ignored.
  void compute(const GraphTable& table, const FixedPhase& phase, const FixedExtraEdge* extra, size_t extra_count,
               const uint8_t* hold_base, uint16_t* cmp_out) const;

  /// F: weights are multiples of 2^-F.
  int fraction_bits() const { return frac_bits_; }

 private:
  int32_t quantize(float w, float bound) const;

  int32_t w_q_[kMaxEdges] = {};
  int frac_bits_ = 0;
  float extra_bound_ = 0.0f;
};

/// Sums of the Q14 phase vectors per subgraph (left = even nodes, right = odd).
struct OrderSumsQ14 {
  int32_t sin_sum[2];
  int32_t cos_sum[2];
  uint16_t count[2];
};
OrderSumsQ14 order_sums_q14(const FixedPhase& phase, const uint8_t* include, size_t node_count);

/// One subgraph's order parameter from its Q14 sums, in integers only
/// (CORDIC): r in R_COUNTS (|sum| / count, at most R_COUNTS) and the mean
/// phase psi in ANGLE_COUNTS. count 0 gives 0, 0.
struct OrderCounts {
  uint16_t r_counts;
  uint16_t psi_counts;
};
OrderCounts order_counts_q14(int32_t sin_sum, int32_t cos_sum, uint16_t count);

/// Order parameters from the Q14 phase vectors: integer sums, then one square
/// root and one atan2 per subgraph.
OrderParams compute_order_fixed(const FixedPhase& phase, const uint8_t* include, size_t node_count);

}  // namespace sg
