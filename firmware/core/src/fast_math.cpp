// Polynomials fitted by least squares on Chebyshev nodes (then rounded to
// float); see fast_math.hpp for the accuracy each one reaches.
#include "sg/fast_math.hpp"

#include "sg/bytes.hpp"

namespace sg {
namespace {

// sin(pi/2 f) = f * S(f^2), cos(pi/2 f) = 1 + f^2 * C(f^2), f in [0, 1]
constexpr float kS0 = 1.570796251e+00f, kS1 = -6.459634304e-01f, kS2 = 7.968873531e-02f,
                kS3 = -4.672547337e-03f, kS4 = 1.509557915e-04f;
constexpr float kC1 = -1.233700514e+00f, kC2 = 2.536693513e-01f, kC3 = -2.086277679e-02f,
                kC4 = 9.178164182e-04f, kC5 = -2.385930384e-05f;
// atan(u) = u * A(u^2), |u| <= tan(pi/8)
constexpr float kA0 = 1.0f, kA1 = -3.333327770e-01f, kA2 = 1.999721974e-01f, kA3 = -1.422654986e-01f,
                kA4 = 1.049362868e-01f, kA5 = -5.864045769e-02f;
constexpr float kTanPi8 = 0.414213562f;
constexpr float kLn2 = 0.693147180560f;

uint32_t bits_of(float x) {
  uint32_t b;
  copy_bytes(&b, &x, sizeof b);
  return b;
}
float float_of(uint32_t b) {
  float x;
  copy_bytes(&x, &b, sizeof x);
  return x;
}

// Quarter-turn polynomial evaluation, then rotation by the quadrant.
SinCos quadrant_sincos(uint32_t quadrant, float f) {
  const float f2 = f * f;
  const float s = f * ((((kS4 * f2 + kS3) * f2 + kS2) * f2 + kS1) * f2 + kS0);
  const float c = 1.0f + f2 * ((((kC5 * f2 + kC4) * f2 + kC3) * f2 + kC2) * f2 + kC1);
  switch (quadrant & 3u) {
    case 0: return {s, c};
    case 1: return {c, -s};
    case 2: return {-s, -c};
    default: return {-c, s};
  }
}

float atan_unit(float t) {  // t in [0, 1]
  float base = 0.0f;
  float u = t;
  if (t > kTanPi8) {
    base = kPi / 4.0f;
    u = (t - 1.0f) / (t + 1.0f);
  }
  const float u2 = u * u;
  return base + u * (((((kA5 * u2 + kA4) * u2 + kA3) * u2 + kA2) * u2 + kA1) * u2 + kA0);
}

// angle / (2 pi) minus its floor, in [0, 1]. Two-part (Cody-Waite) reduction:
// k * kTwoPiHi is exact for |k| < 2^16, so large angles keep their accuracy.
float reduced_turns(float angle_rad) {
  constexpr float kTwoPiHi = 6.28125f;                // 8 significant bits
  constexpr float kTwoPiLo = 1.935307179586477e-3f;  // 2 pi - kTwoPiHi
  const float k = floor_f(angle_rad * (1.0f / kTwoPi));
  const float r = (angle_rad - k * kTwoPiHi) - k * kTwoPiLo;
  float turns = r * (1.0f / kTwoPi);
  if (turns < 0.0f) turns += 1.0f;
  if (turns >= 1.0f) turns -= 1.0f;
  return turns;
}

}  // namespace

bool is_finite(float x) { return (bits_of(x) & 0x7F800000u) != 0x7F800000u; }

SinCos sincos_counts(uint16_t counts) {
  const uint32_t quadrant = counts >> 14;
  const float f = static_cast<float>(counts & 0x3FFFu) * (1.0f / 16384.0f);
  return quadrant_sincos(quadrant, f);
}

float floor_f(float x) {
  if (!(x > -2147483648.0f && x < 2147483648.0f)) return x;  // huge (already integral) or NaN
  const int32_t i = static_cast<int32_t>(x);  // truncates toward zero
  float fi = static_cast<float>(i);
  if (fi > x) fi -= 1.0f;
  return fi;
}

SinCos sincos_rad(float angle_rad) {
  if (!is_finite(angle_rad)) return {0.0f, 1.0f};
  const float q = reduced_turns(angle_rad) * 4.0f;
  uint32_t quadrant = static_cast<uint32_t>(q);
  if (quadrant > 3) quadrant = 3;
  return quadrant_sincos(quadrant, q - static_cast<float>(quadrant));
}

float atan2_rad(float y, float x) {
  if (!is_finite(x) || !is_finite(y)) return 0.0f;
  const float ax = abs_f(x);
  const float ay = abs_f(y);
  if (ax == 0.0f && ay == 0.0f) return 0.0f;
  float a = ay <= ax ? atan_unit(ay / ax) : kPi / 2.0f - atan_unit(ax / ay);
  if (x < 0.0f) a = kPi - a;
  return y < 0.0f ? -a : a;
}

float sqrt_f(float x) {
  if (!(x > 0.0f) || !is_finite(x)) return 0.0f;
  // Initial guess from halving the exponent, then Newton steps (quadratic).
  float g = float_of((bits_of(x) >> 1) + 0x1FC00000u);
  for (int i = 0; i < 4; ++i) g = 0.5f * (g + x / g);
  return g;
}

float ln_f(float x) {
  if (!(x > 0.0f) || !is_finite(x)) return 0.0f;
  const uint32_t b = bits_of(x);
  int32_t e = static_cast<int32_t>((b >> 23) & 0xFFu) - 127;
  float m = float_of((b & 0x007FFFFFu) | 0x3F800000u);  // [1, 2)
  if (e == -127) {  // subnormal: not needed by the core, approximate as tiny
    return -87.0f;
  }
  if (m > 1.41421356f) {  // keep s small: m in [0.707, 1.414]
    m *= 0.5f;
    e += 1;
  }
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float series = s * (2.0f + s2 * (2.0f / 3.0f + s2 * (2.0f / 5.0f + s2 * (2.0f / 7.0f + s2 * (2.0f / 9.0f)))));
  return static_cast<float>(e) * kLn2 + series;
}

float wrap_pi(float x) {
  if (!is_finite(x)) return 0.0f;
  const float k = floor_f((x + kPi) * (1.0f / kTwoPi));
  float y = x - k * kTwoPi;
  if (y <= -kPi) y += kTwoPi;
  if (y > kPi) y -= kTwoPi;
  return y;
}

uint16_t rad_to_counts(float angle_rad) {
  if (!is_finite(angle_rad)) return 0;
  const float turns = reduced_turns(angle_rad);
  const uint32_t c = static_cast<uint32_t>(turns * 65536.0f + 0.5f);
  return static_cast<uint16_t>(c & 0xFFFFu);
}

float counts_to_rad(uint16_t counts) { return static_cast<float>(counts) * (kTwoPi / 65536.0f); }

}  // namespace sg
