// Order parameter and mean phase per subgraph (paper eq. 1 and the CBE
// section): r = |mean of e^{i theta}|, psi = atan2(sum sin, sum cos), for the
// left nodes (even) and the right nodes (odd), plus the wrapped left-right
// phase error against a target.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/law.hpp"

namespace sg {

struct OrderParams {
  float r_left = 0.0f;
  float psi_left_rad = 0.0f;  ///< (-pi, pi]
  float r_right = 0.0f;
  float psi_right_rad = 0.0f;
  uint16_t n_left = 0;   ///< nodes that contributed
  uint16_t n_right = 0;
  // The same in the telemetry's units (r in R_COUNTS, psi in ANGLE_COUNTS),
  // made by the arithmetic that computed the tick: the integer law fills
  // them without a float operation, so sending them costs a chip without an
  // FPU nothing, and the float fields above are derived from them there.
  uint16_t r_left_counts = 0;
  uint16_t r_right_counts = 0;
  uint16_t psi_left_counts = 0;
  uint16_t psi_right_counts = 0;
};

/// Computes both subgraphs over nodes 0..node_count-1 with include[i] != 0.
OrderParams compute_order(const PhaseVectors& phase, const uint8_t* include, size_t node_count);

/// wrap(psi_left - psi_right - target) into (-pi, pi]: the CBE phase error.
float phase_error_rad(const OrderParams& o, float target_rad);

}  // namespace sg
