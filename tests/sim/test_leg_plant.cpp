// The realistic leg must reproduce its design targets when integrated in time
// (dead zone, reference frequency, doubled sensitivity), spread like the
// paper's legs, and the ideal leg must be exactly linear.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "sg/sim/leg_plant.hpp"

using namespace sg::sim;

namespace {
constexpr double kTwoPi = 6.283185307179586;

// Revolutions per second measured by integrating (settle 2 s, measure 4 s).
double measured_hz(LegPlant leg, double duty, double dt = 0.001) {
  for (int i = 0; i < 2000; ++i) leg.step(dt, duty);
  double total = 0, last = leg.angle_rad();
  const int n = static_cast<int>(4.0 / dt);
  for (int i = 0; i < n; ++i) {
    leg.step(dt, duty);
    double d = leg.angle_rad() - last;
    if (d < -M_PI) d += kTwoPi;
    total += d;
    last = leg.angle_rad();
  }
  return total / kTwoPi / 4.0;
}
}  // namespace

TEST_CASE("nominal leg reaches its design frequency and has the designed dead zone") {
  const MotorDesign d;
  const LegParams p = nominal_leg_params(d);
  const double f_ref = measured_hz(LegPlant(p), d.ref_duty);
  CHECK(f_ref == doctest::Approx(d.ref_freq_hz).epsilon(0.01));
  CHECK(f_ref == doctest::Approx(steady_leg_freq_hz(p, d.ref_duty)).epsilon(0.01));
  // Below the dead zone the leg does not turn at all, from rest.
  CHECK(measured_hz(LegPlant(p), d.dead_zone_duty * 0.95) == 0.0);
  CHECK(steady_leg_freq_hz(p, d.dead_zone_duty * 0.95) == 0.0);
  // Just above it (and above the breakaway torque) it does.
  CHECK(measured_hz(LegPlant(p), d.dead_zone_duty * d.static_over_coulomb * 1.05) > 0.0);
}

TEST_CASE("sensitivity near mid-range is about twice that of a linear motor with the same mid frequency") {
  const MotorDesign d;
  const LegParams p = nominal_leg_params(d);
  const double lo = measured_hz(LegPlant(p), 0.45), hi = measured_hz(LegPlant(p), 0.55);
  const double slope = (hi - lo) / 0.1;                  // Hz per unit duty
  const double linear_slope = d.ref_freq_hz / d.ref_duty;  // motor through the origin
  CHECK(slope / linear_slope == doctest::Approx(d.ref_duty / (d.ref_duty - d.dead_zone_duty)).epsilon(0.03));
  CHECK(slope / linear_slope > 1.8);
}

TEST_CASE("stuck leg stays put under a drive below static friction, moving leg coasts to a stop") {
  const LegParams p = nominal_leg_params(MotorDesign{});
  LegPlant leg(p);
  leg.set_angle_rad(1.0);
  for (int i = 0; i < 3000; ++i) leg.step(0.001, 0.26);  // above Coulomb, below breakaway
  CHECK(leg.angle_rad() == 1.0);
  for (int i = 0; i < 2000; ++i) leg.step(0.001, 0.5);
  CHECK(leg.leg_speed_rad_s() > 1.0);
  for (int i = 0; i < 2000; ++i) leg.step(0.001, 0.0);
  CHECK(leg.leg_speed_rad_s() == 0.0);  // friction stops it, never reverses it
}

TEST_CASE("per-leg spread gives free-running frequencies near 0.2 Hz std at comparator 1000") {
  const LegParams nominal = nominal_leg_params(MotorDesign{});
  std::vector<double> f;
  for (uint32_t i = 0; i < 1000; ++i) {
    Rng rng(42, RngStream::plant_spread, i);
    f.push_back(steady_leg_freq_hz(spread_leg_params(nominal, LegSpread{}, rng), 0.5));
  }
  double mean = 0, var = 0;
  for (double x : f) mean += x / f.size();
  for (double x : f) var += (x - mean) * (x - mean) / (f.size() - 1);
  CHECK(mean == doctest::Approx(2.0).epsilon(0.03));
  CHECK(std::sqrt(var) > 0.15);
  CHECK(std::sqrt(var) < 0.25);
}

TEST_CASE("spread is deterministic per (seed, leg) and differs between legs") {
  const LegParams nominal = nominal_leg_params(MotorDesign{});
  Rng a(7, RngStream::plant_spread, 3), b(7, RngStream::plant_spread, 3), c(7, RngStream::plant_spread, 4);
  const LegParams pa = spread_leg_params(nominal, LegSpread{}, a);
  const LegParams pb = spread_leg_params(nominal, LegSpread{}, b);
  const LegParams pc = spread_leg_params(nominal, LegSpread{}, c);
  CHECK(pa.coulomb_nm == pb.coulomb_nm);
  CHECK(pa.resistance_ohm == pb.resistance_ohm);
  CHECK(pa.coulomb_nm != pc.coulomb_nm);
}

TEST_CASE("ideal leg turns at exactly 2*pi*F*duty") {
  LegPlant leg = LegPlant::ideal(4.0);
  leg.set_angle_rad(0.25);
  const double duty = 0.3;
  const double dt = 0.0005;
  const int n = 300;
  for (int i = 0; i < n; ++i) leg.step(dt, duty);
  const double expect = std::fmod(0.25 + kTwoPi * 4.0 * duty * dt * n, kTwoPi);
  CHECK(leg.angle_rad() == doctest::Approx(expect).epsilon(1e-12));
  leg.set_speed_scale(0.0);
  leg.step(0.1, 1.0);
  CHECK(leg.angle_rad() == doctest::Approx(expect).epsilon(1e-12));
}

TEST_CASE("floor contact loads the leg during the stance arc only") {
  const LegParams p = nominal_leg_params(MotorDesign{});
  LegPlant free_leg(p), floor_leg(p);
  FloorContact c;
  c.enabled = true;
  floor_leg.set_floor_contact(c);
  const double f_free = measured_hz(free_leg, 0.5), f_floor = measured_hz(floor_leg, 0.5);
  CHECK(f_floor < f_free);
  CHECK(f_floor > 0.5 * f_free);
  int touching = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    floor_leg.step(0.0005, 0.5);
    touching += floor_leg.touching_floor() ? 1 : 0;
  }
  const double share = static_cast<double>(touching) / n;
  // Slower in stance, so it spends at least its arc's share of the time there.
  CHECK(share > c.stance_width_rad / kTwoPi * 0.9);
  CHECK(share < 0.7);
  CHECK_FALSE(free_leg.touching_floor());
}

TEST_CASE("speed scale and extra load change the leg speed in the expected direction") {
  const LegParams p = nominal_leg_params(MotorDesign{});
  LegPlant fast(p), loaded(p);
  fast.set_speed_scale(2.0);
  loaded.set_extra_load_nm(0.004);
  const double base = measured_hz(LegPlant(p), 0.5);
  CHECK(measured_hz(fast, 0.5) == doctest::Approx(2 * base).epsilon(0.01));
  CHECK(measured_hz(loaded, 0.5) < base);
}
