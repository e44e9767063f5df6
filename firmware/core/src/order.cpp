// Circular means of the two subgraphs.
#include "sg/order.hpp"

#include "sg/fast_math.hpp"
#include "sg/proto/messages.hpp"

namespace sg {

OrderParams compute_order(const PhaseVectors& phase, const uint8_t* include, size_t node_count) {
  float s[2] = {0.0f, 0.0f};
  float c[2] = {0.0f, 0.0f};
  uint16_t n[2] = {0, 0};
  for (size_t i = 0; i < node_count && i < kMaxNodes; ++i) {
    if (include != nullptr && include[i] == 0) continue;
    const size_t side = i & 1u;
    s[side] += phase.sin_v[i];
    c[side] += phase.cos_v[i];
    ++n[side];
  }
  OrderParams o;
  o.n_left = n[0];
  o.n_right = n[1];
  for (size_t side = 0; side < 2; ++side) {
    if (n[side] == 0) continue;
    const float r = sqrt_f(s[side] * s[side] + c[side] * c[side]) / static_cast<float>(n[side]);
    const float psi = atan2_rad(s[side], c[side]);
    const float r_clamped = r > 1.0f ? 1.0f : r;
    const uint16_t r_counts = static_cast<uint16_t>(r_clamped * static_cast<float>(proto::kRCounts) + 0.5f);
    if (side == 0) {
      o.r_left = r_clamped;
      o.psi_left_rad = psi;
      o.r_left_counts = r_counts;
      o.psi_left_counts = rad_to_counts(psi);
    } else {
      o.r_right = r_clamped;
      o.psi_right_rad = psi;
      o.r_right_counts = r_counts;
      o.psi_right_counts = rad_to_counts(psi);
    }
  }
  return o;
}

float phase_error_rad(const OrderParams& o, float target_rad) {
  // Wrap the difference first so the subtraction of the target stays small.
  return wrap_pi(wrap_pi(o.psi_left_rad - o.psi_right_rad) - target_rad);
}

}  // namespace sg
