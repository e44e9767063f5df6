// The core's own single-precision math. Results depend only on IEEE-754
// single-precision add/multiply/divide in a fixed order, so the host build,
// the ESP32 FPU and the soft-float RISC-V build agree bit for bit (as long
// as the compiler does not contract a*b+c into a fused multiply-add: build
// the core with -ffp-contract=off on targets that have FMA). No libm needed.
#pragma once

#include <cstdint>

namespace sg {

inline constexpr float kPi = 3.14159265358979f;
inline constexpr float kTwoPi = 6.28318530717959f;
inline constexpr uint32_t kAngleCountsPerTurn = 65536;

struct SinCos {
  float s;
  float c;
};

/// True unless x is NaN or +-infinity.
bool is_finite(float x);
/// sin and cos of an angle given in ANGLE_COUNTS (65536 per turn); exact
/// integer range reduction, |error| < 3e-7.
SinCos sincos_counts(uint16_t counts);
/// sin and cos of an angle in radians (any finite value; NaN gives 0, 1).
SinCos sincos_rad(float angle_rad);
/// atan2 with |error| < 1e-6 rad, result in (-pi, pi]; atan2(0, 0) = 0.
float atan2_rad(float y, float x);
/// Square root (x <= 0 or NaN gives 0).
float sqrt_f(float x);
/// Natural logarithm (x <= 0 or NaN gives 0).
float ln_f(float x);
/// Largest integer-valued float <= x, for |x| < 2^31.
float floor_f(float x);
/// Wraps into (-pi, pi]; NaN gives 0.
float wrap_pi(float x);
/// Radians -> ANGLE_COUNTS, wrapped into [0, 65536); NaN gives 0.
uint16_t rad_to_counts(float angle_rad);
/// ANGLE_COUNTS -> radians in [0, 2 pi).
float counts_to_rad(uint16_t counts);
/// |x|
inline float abs_f(float x) { return x < 0.0f ? -x : x; }

}  // namespace sg
