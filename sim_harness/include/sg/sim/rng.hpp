// Deterministic pseudo-random numbers for the emulator.
//
// Every random thing in the simulation (parameter spread, encoder noise, radio
// loss) draws from its own Rng stream derived from the one --seed, so adding
// noise in one place never shifts the numbers another model sees, and the same
// seed always gives the same run. xoshiro256** seeded through splitmix64; no
// std::rand, no std::random_device, no distribution objects whose output may
// differ between standard libraries.
#pragma once

#include <cmath>
#include <cstdint>

namespace sg::sim {

/// Stream identifiers: one per kind of consumer, combined with an index.
enum class RngStream : uint32_t {
  plant_spread = 1,
  encoder = 2,
  radio = 3,
  clock = 4,
  initial_angle = 5,
  misc = 6,
  air = 7,          ///< the airtime model's backoffs and send instants
  clock_drift = 8,  ///< each device's crystal error
};

class Rng {
 public:
  /// A stream fully determined by (seed, stream, index).
  Rng(uint64_t seed, RngStream stream, uint32_t index = 0) {
    uint64_t x = seed ^ (static_cast<uint64_t>(stream) << 40) ^ (static_cast<uint64_t>(index) << 8) ^
                 0x5EED5EED5EED5EEDull;
    for (uint64_t& s : s_) s = splitmix64(&x);
  }

  uint64_t next_u64() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * (1.0 / 9007199254740992.0); }

  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  /// True with probability p.
  bool chance(double p) { return p > 0.0 && uniform() < p; }

  /// Uniform integer in [0, n) (n > 0); the tiny modulo bias is irrelevant here.
  uint32_t below(uint32_t n) { return static_cast<uint32_t>(next_u64() % n); }

  /// Standard normal (Box-Muller; the second value is discarded so the stream
  /// position depends only on the number of calls).
  double normal() {
    double u1 = uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t splitmix64(uint64_t* x) {
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  uint64_t s_[4];
};

}  // namespace sg::sim
