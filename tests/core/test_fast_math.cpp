#include <doctest/doctest.h>

#include <cmath>
#include <initializer_list>
#include <limits>

#include "sg/fast_math.hpp"

TEST_CASE("sincos_counts matches libm over every 7th count") {
  double worst = 0.0;
  for (uint32_t c = 0; c < 65536; c += 7) {
    const double a = c * (2.0 * M_PI / 65536.0);
    const sg::SinCos sc = sg::sincos_counts(static_cast<uint16_t>(c));
    worst = std::fmax(worst, std::fabs(sc.s - std::sin(a)));
    worst = std::fmax(worst, std::fabs(sc.c - std::cos(a)));
  }
  CHECK(worst < 3e-7);
}

TEST_CASE("sincos_rad matches libm, including negative and large angles") {
  double worst = 0.0;
  for (int i = -20000; i <= 20000; ++i) {
    const float a = static_cast<float>(i) * 0.00731f;
    const sg::SinCos sc = sg::sincos_rad(a);
    worst = std::fmax(worst, std::fabs(sc.s - std::sin(static_cast<double>(a))));
    worst = std::fmax(worst, std::fabs(sc.c - std::cos(static_cast<double>(a))));
  }
  CHECK(worst < 2e-6);  // range reduction in float costs a few ulps at |a| ~ 146
  const sg::SinCos bad = sg::sincos_rad(std::numeric_limits<float>::quiet_NaN());
  CHECK(bad.s == 0.0f);
  CHECK(bad.c == 1.0f);
}

TEST_CASE("atan2_rad matches libm in every quadrant") {
  double worst = 0.0;
  for (int i = 0; i < 3600; ++i) {
    const double a = -M_PI + (i + 0.5) * (2.0 * M_PI / 3600.0);
    for (double r : {1e-3, 1.0, 250.0}) {
      const float y = static_cast<float>(r * std::sin(a));
      const float x = static_cast<float>(r * std::cos(a));
      worst = std::fmax(worst, std::fabs(sg::atan2_rad(y, x) - std::atan2(static_cast<double>(y), static_cast<double>(x))));
    }
  }
  CHECK(worst < 1e-6);
  CHECK(sg::atan2_rad(0.0f, 0.0f) == 0.0f);
  CHECK(sg::atan2_rad(0.0f, -1.0f) == doctest::Approx(M_PI));
}

TEST_CASE("sqrt_f and ln_f") {
  for (float x : {1e-6f, 0.25f, 1.0f, 2.0f, 3.0f, 1000.0f, 123456.0f}) {
    CHECK(sg::sqrt_f(x) == doctest::Approx(std::sqrt(x)).epsilon(1e-6));
    CHECK(sg::ln_f(x) == doctest::Approx(std::log(x)).epsilon(1e-6));
  }
  CHECK(sg::ln_f(1.0f) == 0.0f);
  CHECK(sg::sqrt_f(-1.0f) == 0.0f);
  CHECK(sg::ln_f(0.0f) == 0.0f);
}

TEST_CASE("wrap_pi lands in (-pi, pi] and keeps the angle") {
  for (int i = -5000; i <= 5000; ++i) {
    const float x = static_cast<float>(i) * 0.0123f;
    const float w = sg::wrap_pi(x);
    CHECK(w > -static_cast<float>(M_PI) - 1e-6f);
    CHECK(w <= static_cast<float>(M_PI) + 1e-6f);
    CHECK(std::fabs(std::remainder(static_cast<double>(x) - w, 2.0 * M_PI)) < 1e-4);
  }
  CHECK(sg::wrap_pi(std::numeric_limits<float>::infinity()) == 0.0f);
}

TEST_CASE("angle count conversions round trip") {
  for (uint32_t c = 0; c < 65536; c += 13) {
    CHECK(sg::rad_to_counts(sg::counts_to_rad(static_cast<uint16_t>(c))) == c);
  }
  CHECK(sg::rad_to_counts(-static_cast<float>(M_PI) / 2.0f) == 49152);
  CHECK(sg::rad_to_counts(std::numeric_limits<float>::quiet_NaN()) == 0);
  CHECK(sg::is_finite(1.0f));
  CHECK_FALSE(sg::is_finite(std::numeric_limits<float>::infinity()));
  CHECK_FALSE(sg::is_finite(std::numeric_limits<float>::quiet_NaN()));
}
