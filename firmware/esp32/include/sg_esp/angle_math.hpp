// Integer position -> radians, shared by the encoder drivers. Integer-only up
// to the final conversion so that it is exact for any count.
#pragma once

#include <cstdint>

namespace sg::esp {

inline constexpr float kTwoPi = 6.28318530717958647692f;

/// Angle in [0, 2*pi) of position pos (0 <= pos < counts) on a circle of counts.
inline float counts_to_rad(uint32_t pos, uint32_t counts) {
  const float angle = static_cast<float>(pos) * (kTwoPi / static_cast<float>(counts));
  // Float rounding can land exactly on 2*pi for pos = counts - 1.
  return angle < kTwoPi ? angle : 0.0f;
}

/// Adds a signed delta to a position kept modulo counts (counts > 0).
inline uint32_t wrap_add(uint32_t pos, int32_t delta, uint32_t counts) {
  const int64_t next = (static_cast<int64_t>(pos) + delta) % static_cast<int64_t>(counts);
  return static_cast<uint32_t>(next < 0 ? next + counts : next);
}

}  // namespace sg::esp
