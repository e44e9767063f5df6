// The integer law's float edges: quantizing weights (once per table, and the
// few learned links per tick) and turning the order sums into r and psi.
// Kept apart from law_fixed.cpp so that the per-edge path stays integer-only.
#include "sg/fast_math.hpp"
#include "sg/law_fixed.hpp"
#include "sg/proto/messages.hpp"

namespace sg {
namespace {

float pow2(int e) {
  float v = 1.0f;
  for (int i = 0; i < e; ++i) v *= 2.0f;
  for (int i = 0; i > e; --i) v *= 0.5f;
  return v;
}

// At the smallest F, a node's sum of |w| must stay below 2^(30 - 14 - F).
constexpr float kMaxNodeAbsSum = 67108864.0f;  // 2^26 for F = -10
static_assert(FixedLaw::kMinFractionBits == -10, "kMaxNodeAbsSum is 2^(16 - kMinFractionBits)");
static_assert(static_cast<float>(kMaxNodes) * static_cast<float>(proto::kMaxAbsWeight) < kMaxNodeAbsSum / 2.0f,
              "a full row of the largest weights fits at the smallest F with room for extra edges");

}  // namespace

void FixedLaw::prepare(const GraphTable& table, float extra_abs_bound) {
  const size_t nodes = table.nodes();
  const uint16_t* row = table.row_begin();
  const float* w = table.weight();
  extra_bound_ = is_finite(extra_abs_bound) && extra_abs_bound > 0.0f ? extra_abs_bound : 0.0f;
  if (extra_bound_ > kMaxNodeAbsSum / 2.0f) extra_bound_ = kMaxNodeAbsSum / 2.0f;
  float worst = 0.0f;
  for (size_t i = 0; i < nodes; ++i) {
    float sum = extra_bound_;
    for (size_t e = row[i]; e < row[i + 1]; ++e) sum += abs_f(w[e]);
    if (sum > worst) worst = sum;
  }
  // Largest F with worst * 2^F * 2^14 < 2^30 (the int32 sums keep one bit of
  // headroom for the quantization's rounding).
  int f = kMaxFractionBits;
  while (f > kMinFractionBits && worst * pow2(f + 14) >= 1073741824.0f) --f;
  frac_bits_ = f;
  const size_t edges = table.edges();
  for (size_t e = 0; e < edges && e < kMaxEdges; ++e) w_q_[e] = quantize(w[e], 0.0f);
  for (size_t e = edges; e < kMaxEdges; ++e) w_q_[e] = 0;
}

int32_t FixedLaw::quantize(float w, float bound) const {
  if (!is_finite(w)) return 0;
  if (bound > 0.0f) {
    if (w > bound) w = bound;
    if (w < -bound) w = -bound;
  }
  const float scaled = w * pow2(frac_bits_);
  // prepare() chose F so that |scaled| fits: a table weight is at most the
  // worst node's sum, an extra weight at most the bound.
  return static_cast<int32_t>(scaled < 0.0f ? scaled - 0.5f : scaled + 0.5f);
}

size_t FixedLaw::quantize_extras(const ExtraEdge* extra, size_t count, FixedExtraEdge* out, size_t cap) const {
  size_t n = 0;
  for (size_t k = 0; k < count && n < cap; ++k) {
    out[n++] = FixedExtraEdge{extra[k].src, extra[k].dst, quantize(extra[k].weight, extra_bound_)};
  }
  return n;
}

OrderParams compute_order_fixed(const FixedPhase& phase, const uint8_t* include, size_t node_count) {
  const OrderSumsQ14 sums = order_sums_q14(phase, include, node_count);
  OrderParams o;
  o.n_left = sums.count[0];
  o.n_right = sums.count[1];
  for (size_t side = 0; side < 2; ++side) {
    if (sums.count[side] == 0) continue;
    const OrderCounts q = order_counts_q14(sums.sin_sum[side], sums.cos_sum[side], sums.count[side]);
    // The float view for the learner and the tests, from the integers: two
    // conversions and a multiply each instead of a float sqrt and atan2.
    const float r = static_cast<float>(q.r_counts) * (1.0f / static_cast<float>(proto::kRCounts));
    // ANGLE_COUNTS [0, 65536) onto (-pi, pi]: half a turn stays +pi.
    const float psi = q.psi_counts > 32768u ? counts_to_rad(q.psi_counts) - kTwoPi : counts_to_rad(q.psi_counts);
    if (side == 0) {
      o.r_left = r;
      o.psi_left_rad = psi;
      o.r_left_counts = q.r_counts;
      o.psi_left_counts = q.psi_counts;
    } else {
      o.r_right = r;
      o.psi_right_rad = psi;
      o.r_right_counts = q.r_counts;
      o.psi_right_counts = q.psi_counts;
    }
  }
  return o;
}

}  // namespace sg
