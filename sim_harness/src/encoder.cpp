#include "sg/sim/encoder.hpp"

#include <cmath>

namespace sg::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586;

double quantise(double a, double counts) {
  a = std::fmod(a, kTwoPi);
  if (a < 0) a += kTwoPi;
  double q = std::floor(a * counts / kTwoPi);
  if (q >= counts) q = 0;
  return q * kTwoPi / counts;
}
}  // namespace

Status LegEncoder::read(double true_angle_rad, float* angle_rad) {
  switch (fault_) {
    case EncoderFault::off:
      return Status::io_error;
    case EncoderFault::stuck:
      if (have_last_) {
        *angle_rad = last_;
        return Status::ok;
      }
      break;  // never read before: behaves as a working sensor once, then sticks
    case EncoderFault::garbage:
      *angle_rad = static_cast<float>(rng_.uniform(0.0, kTwoPi));
      if (*angle_rad >= static_cast<float>(kTwoPi)) *angle_rad = 0.0f;
      return Status::ok;
    case EncoderFault::none:
      break;
  }
  double a = true_angle_rad;
  if (spec_.noise_rad > 0) a += spec_.noise_rad * rng_.normal();
  switch (spec_.kind) {
    case EncoderKind::ideal:
      a = std::fmod(a, kTwoPi);
      if (a < 0) a += kTwoPi;
      break;
    case EncoderKind::quadrature:
      a = quantise(a, static_cast<double>(spec_.counts_per_rev));
      break;
    case EncoderKind::absolute12:
      a = quantise(a, 4096.0);
      break;
  }
  float f = static_cast<float>(a);
  if (f >= static_cast<float>(kTwoPi)) f = 0.0f;  // float rounding must not leave [0, 2*pi)
  last_ = f;
  have_last_ = true;
  *angle_rad = f;
  return Status::ok;
}

SimEncoderInput::SimEncoderInput(const LegPlant* left, const LegPlant* right, const EncoderSpec& spec,
                                 uint64_t seed, uint32_t module)
    : plant_{left, right},
      left_(spec, Rng(seed, RngStream::encoder, 2 * module)),
      right_(spec, Rng(seed, RngStream::encoder, 2 * module + 1)) {}

Status SimEncoderInput::read_angle(Side side, float* angle_rad) {
  if (angle_rad == nullptr) return Status::bad_field;
  const int s = side == Side::left ? 0 : 1;
  return leg(side).read(plant_[s]->angle_rad(), angle_rad);
}

}  // namespace sg::sim
