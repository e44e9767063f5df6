// Encoders: quantisation, noise and faults as the firmware sees them.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>

#include "sg/sim/encoder.hpp"

using namespace sg::sim;
using sg::Side;
using sg::Status;

namespace {
constexpr double kTwoPi = 6.283185307179586;
double wrapped_diff(double a, double b) {
  double d = std::fmod(a - b + 3 * M_PI, kTwoPi) - M_PI;
  return d;
}
}  // namespace

TEST_CASE("absolute 12-bit and quadrature encoders quantise to their resolution") {
  for (uint32_t cpr : {4096u, 1024u, 48u}) {
    EncoderSpec spec;
    spec.kind = cpr == 4096u ? EncoderKind::absolute12 : EncoderKind::quadrature;
    spec.counts_per_rev = cpr;
    LegEncoder enc(spec, Rng(1, RngStream::encoder));
    double worst = 0;
    for (int i = 0; i < 5000; ++i) {
      const double a = i * 0.00731;
      float out = -1;
      REQUIRE(enc.read(a, &out) == Status::ok);
      CHECK(out >= 0.0f);
      CHECK(out < static_cast<float>(kTwoPi));
      const double e = wrapped_diff(a, out);
      CHECK(e >= -1e-6);  // floor quantisation: never ahead of the true angle
      worst = std::max(worst, e);
    }
    CHECK(worst <= kTwoPi / cpr + 1e-6);
    CHECK(worst > 0.5 * kTwoPi / cpr);  // really quantised, not exact
  }
}

TEST_CASE("ideal encoder is exact (to float) and noise has the configured spread") {
  LegEncoder ideal(EncoderSpec{EncoderKind::ideal, 0, 0.0}, Rng(1, RngStream::encoder));
  float out = 0;
  REQUIRE(ideal.read(1.2345678, &out) == Status::ok);
  CHECK(out == doctest::Approx(1.2345678).epsilon(1e-7));

  LegEncoder noisy(EncoderSpec{EncoderKind::ideal, 0, 0.01}, Rng(2, RngStream::encoder));
  double sum = 0, sum2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    REQUIRE(noisy.read(3.0, &out) == Status::ok);
    sum += out - 3.0;
    sum2 += (out - 3.0) * (out - 3.0);
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  CHECK(std::fabs(mean) < 0.001);
  CHECK(sd == doctest::Approx(0.01).epsilon(0.05));
}

TEST_CASE("encoder faults: off fails without touching the output, stuck repeats, garbage lies") {
  LegEncoder enc(EncoderSpec{}, Rng(3, RngStream::encoder));
  float out = 0;
  REQUIRE(enc.read(1.0, &out) == Status::ok);
  const float good = out;
  enc.set_fault(EncoderFault::off);
  float untouched = 42.0f;
  CHECK(enc.read(2.0, &untouched) == Status::io_error);
  CHECK(untouched == 42.0f);
  enc.set_fault(EncoderFault::stuck);
  REQUIRE(enc.read(2.5, &out) == Status::ok);
  CHECK(out == good);
  enc.set_fault(EncoderFault::garbage);
  float a = 0, b = 0;
  REQUIRE(enc.read(1.0, &a) == Status::ok);
  REQUIRE(enc.read(1.0, &b) == Status::ok);
  CHECK(a != b);
  CHECK(a >= 0.0f);
  CHECK(a < static_cast<float>(kTwoPi));
  enc.set_fault(EncoderFault::none);
  REQUIRE(enc.read(2.0, &out) == Status::ok);
  CHECK(std::fabs(out - 2.0) < kTwoPi / 4096 + 1e-6);
}

TEST_CASE("SimEncoderInput reads the right plant for each side") {
  LegPlant left = LegPlant::ideal(1.0), right = LegPlant::ideal(1.0);
  left.set_angle_rad(1.0);
  right.set_angle_rad(4.0);
  SimEncoderInput in(&left, &right, EncoderSpec{EncoderKind::ideal, 0, 0.0}, 1, 0);
  float l = 0, r = 0;
  REQUIRE(in.read_angle(Side::left, &l) == Status::ok);
  REQUIRE(in.read_angle(Side::right, &r) == Status::ok);
  CHECK(l == doctest::Approx(1.0));
  CHECK(r == doctest::Approx(4.0));
  CHECK(in.read_angle(Side::left, nullptr) == Status::bad_field);
}
