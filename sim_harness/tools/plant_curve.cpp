// sg-plant-curve: prints the realistic plant's free-running frequency curve
// (leg Hz versus comparator), measured by integrating the leg model in time,
// next to the closed-form steady state, plus the spread over many seeded legs.
//
//   sg-plant-curve [--seed S] [--legs N] [--step-us H] [--floor]
//
// Output is a plain table on stdout (one row per comparator); PLANT.md quotes it.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "sg/sim/leg_plant.hpp"

namespace {

constexpr int kTop = 2000;

double measure_freq_hz(sg::sim::LegPlant leg, double duty, double dt_s) {
  // Settle 2 s, then count revolutions over 6 s by unwrapping the angle.
  const int settle = static_cast<int>(2.0 / dt_s);
  const int measure = static_cast<int>(6.0 / dt_s);
  for (int i = 0; i < settle; ++i) leg.step(dt_s, duty);
  double unwrapped = 0, last = leg.angle_rad();
  for (int i = 0; i < measure; ++i) {
    leg.step(dt_s, duty);
    double d = leg.angle_rad() - last;
    if (d < -3.14159265) d += 6.283185307179586;
    unwrapped += d;
    last = leg.angle_rad();
  }
  return unwrapped / 6.283185307179586 / (measure * dt_s);
}

}  // namespace

int main(int argc, char** argv) {
  uint64_t seed = 1;
  int legs = 200;
  double step_us = 1000;
  bool floor = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = std::strtoull(argv[++i], nullptr, 0);
    else if (!std::strcmp(argv[i], "--legs") && i + 1 < argc) legs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--step-us") && i + 1 < argc) step_us = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--floor")) floor = true;
    else {
      std::fprintf(stderr, "usage: sg-plant-curve [--seed S] [--legs N] [--step-us H] [--floor]\n");
      return 2;
    }
  }
  const double dt = step_us * 1e-6;
  const sg::sim::MotorDesign design;
  const sg::sim::LegParams nominal = sg::sim::nominal_leg_params(design);
  std::vector<sg::sim::LegParams> spread;
  for (int l = 0; l < legs; ++l) {
    sg::sim::Rng rng(seed, sg::sim::RngStream::plant_spread, static_cast<uint32_t>(l));
    spread.push_back(sg::sim::spread_leg_params(nominal, sg::sim::LegSpread{}, rng));
  }
  std::printf("# nominal: V=%.2f R=%.2f L=%.2e Ke=%.4e G=%.0f b=%.3e tau_c=%.3e tau_s=%.3e J=%.3e\n",
              nominal.supply_v, nominal.resistance_ohm, nominal.inductance_h, nominal.ke_v_s_per_rad,
              nominal.gear_ratio, nominal.viscous_nm_s, nominal.coulomb_nm, nominal.static_nm,
              nominal.inertia_kg_m2);
  std::printf("# step %.0f us, %d spread legs (seed %llu)%s\n", step_us, legs,
              static_cast<unsigned long long>(seed), floor ? ", floor contact on" : "");
  std::printf("%6s %10s %10s %10s %10s %12s %12s\n", "cmp", "nom_sim_hz", "nom_ss_hz", "mean_hz",
              "std_hz", "dfdcmp_hz", "ideal4_dfdcmp");
  double prev = 0;
  for (int cmp = 0; cmp <= kTop; cmp += 100) {
    const double duty = static_cast<double>(cmp) / kTop;
    sg::sim::LegPlant leg(nominal);
    if (floor) {
      sg::sim::FloorContact c;
      c.enabled = true;
      leg.set_floor_contact(c);
    }
    const double f_sim = measure_freq_hz(leg, duty, dt);
    double sum = 0, sum2 = 0;
    for (const auto& p : spread) {
      const double f = sg::sim::steady_leg_freq_hz(p, duty);
      sum += f;
      sum2 += f * f;
    }
    const double mean = sum / legs;
    const double var = std::max(0.0, sum2 / legs - mean * mean);
    std::printf("%6d %10.4f %10.4f %10.4f %10.4f %12.6f %12.6f\n", cmp, f_sim,
                sg::sim::steady_leg_freq_hz(nominal, duty), mean, std::sqrt(var),
                cmp == 0 ? 0.0 : (f_sim - prev) / 100.0, 4.0 / kTop);
    prev = f_sim;
  }
  return 0;
}
