// Leg encoder models. The firmware sees a leg only through sg::EncoderInput,
// so these decide what the core can know: a homed quadrature encoder with a
// configurable number of counts per leg revolution, a 12-bit absolute
// magnetic sensor, or (for the ideal plant) the exact angle. Gaussian noise is
// added before quantisation; faults make the sensor fail, freeze or lie.
#pragma once

#include <cstdint>

#include "sg/hal.hpp"
#include "sg/sim/leg_plant.hpp"
#include "sg/sim/rng.hpp"

namespace sg::sim {

enum class EncoderKind : uint8_t { ideal, quadrature, absolute12 };

struct EncoderSpec {
  EncoderKind kind = EncoderKind::absolute12;
  uint32_t counts_per_rev = 1024;  ///< quadrature edges per leg revolution (kind quadrature)
  double noise_rad = 0.0;          ///< standard deviation, added before quantisation
};

enum class EncoderFault : uint8_t { none, off, stuck, garbage };

/// One leg's sensor; reads the true angle it is given.
class LegEncoder {
 public:
  LegEncoder(const EncoderSpec& spec, const Rng& rng) : spec_(spec), rng_(rng) {}
  [[nodiscard]] Status read(double true_angle_rad, float* angle_rad);
  void set_fault(EncoderFault f) { fault_ = f; }
  EncoderFault fault() const { return fault_; }
  void set_noise_rad(double n) { spec_.noise_rad = n; }
  const EncoderSpec& spec() const { return spec_; }

 private:
  EncoderSpec spec_;
  Rng rng_;
  EncoderFault fault_ = EncoderFault::none;
  float last_ = 0.0f;
  bool have_last_ = false;
};

/// sg::EncoderInput of one module: its two legs' encoders over its two plants.
class SimEncoderInput final : public EncoderInput {
 public:
  SimEncoderInput(const LegPlant* left, const LegPlant* right, const EncoderSpec& spec, uint64_t seed,
                  uint32_t module);
  [[nodiscard]] Status read_angle(Side side, float* angle_rad) override;
  LegEncoder& leg(Side side) { return side == Side::left ? left_ : right_; }

 private:
  const LegPlant* plant_[2];
  LegEncoder left_;
  LegEncoder right_;
};

}  // namespace sg::sim
