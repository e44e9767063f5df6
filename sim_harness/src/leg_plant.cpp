#include "sg/sim/leg_plant.hpp"

#include <algorithm>
#include <cmath>

namespace sg::sim {
namespace {
constexpr double kTwoPi = 6.283185307179586;

double wrap_angle(double a) {
  // Steps move a leg by far less than a turn: a subtraction is enough (and exact); fmod for the rest.
  if (a >= 0.0 && a < kTwoPi) return a;
  if (a >= kTwoPi && a < 2 * kTwoPi) return a - kTwoPi;
  a = std::fmod(a, kTwoPi);
  if (a < 0) a += kTwoPi;
  if (a >= kTwoPi) a = 0.0;  // fmod of a value just below 2*pi rounding up
  return a;
}

double spread_factor(double sigma, Rng& rng) {
  // Clamped so that a wild draw cannot produce a negative physical constant.
  return std::max(0.2, 1.0 + sigma * rng.normal());
}
}  // namespace

LegParams nominal_leg_params(const MotorDesign& d) {
  // Steady state: w = (V duty - tau_c R / Kt) / (Ke (1 + share)) with b = share Ke^2 / R.
  // Slope dw/dduty = V / (Ke (1 + share)) must equal 2 pi G S, S in leg Hz per unit duty.
  LegParams p;
  p.supply_v = d.supply_v;
  p.resistance_ohm = d.resistance_ohm;
  p.inductance_h = d.inductance_h;
  p.gear_ratio = d.gear_ratio;
  const double slope_hz_per_duty = d.ref_freq_hz / (d.ref_duty - d.dead_zone_duty);
  const double motor_slope = kTwoPi * d.gear_ratio * slope_hz_per_duty;
  p.ke_v_s_per_rad = d.supply_v / ((1.0 + d.viscous_share) * motor_slope);
  p.coulomb_nm = d.dead_zone_duty * p.ke_v_s_per_rad * d.supply_v / d.resistance_ohm;
  p.static_nm = p.coulomb_nm * d.static_over_coulomb;
  const double emf_damping = p.ke_v_s_per_rad * p.ke_v_s_per_rad / d.resistance_ohm;
  p.viscous_nm_s = d.viscous_share * emf_damping;
  p.inertia_kg_m2 = d.mech_time_constant_s * (p.viscous_nm_s + emf_damping);
  return p;
}

LegParams spread_leg_params(const LegParams& n, const LegSpread& s, Rng& rng) {
  LegParams p = n;
  // Draw order is fixed: it is part of the determinism contract.
  p.resistance_ohm *= spread_factor(s.resistance, rng);
  p.ke_v_s_per_rad *= spread_factor(s.ke, rng);
  const double coulomb_factor = spread_factor(s.coulomb, rng);
  p.coulomb_nm *= coulomb_factor;
  p.static_nm *= coulomb_factor;
  p.viscous_nm_s *= spread_factor(s.viscous, rng);
  p.inertia_kg_m2 *= spread_factor(s.inertia, rng);
  return p;
}

double steady_leg_freq_hz(const LegParams& p, double duty) {
  const double drive_nm = p.ke_v_s_per_rad * duty * p.supply_v / p.resistance_ohm;
  if (drive_nm <= p.coulomb_nm) return 0.0;
  const double damping = p.viscous_nm_s + p.ke_v_s_per_rad * p.ke_v_s_per_rad / p.resistance_ohm;
  const double motor_w = (drive_nm - p.coulomb_nm) / damping;
  return motor_w / p.gear_ratio / kTwoPi;
}

LegPlant::LegPlant(const LegParams& params) : mode_(Mode::realistic), params_(params) { refresh_motor_loads(); }

LegPlant LegPlant::ideal(double ideal_hz) {
  LegPlant l;
  l.mode_ = Mode::ideal;
  l.ideal_hz_ = ideal_hz;
  return l;
}

void LegPlant::set_angle_rad(double a) { angle_rad_ = wrap_angle(a); }

double LegPlant::leg_speed_rad_s() const {
  return mode_ == Mode::ideal ? 0.0 : speed_scale_ * motor_w_ / params_.gear_ratio;
}

bool LegPlant::touching_floor() const {
  if (!floor_.enabled) return false;
  double d = std::fabs(angle_rad_ - floor_.stance_center_rad);
  d = std::min(d, kTwoPi - d);
  return d <= 0.5 * floor_.stance_width_rad;
}

void LegPlant::refresh_motor_loads() {
  // Exactly the expressions of load_at_leg_nm() / g for both floor states.
  const double g = params_.gear_ratio;
  resist_swing_nm_ = (extra_load_nm_ + 0.0) / g;
  resist_stance_nm_ = (extra_load_nm_ + floor_.load_nm) / g;
}

void LegPlant::refresh_step_constants(double dt_s) {
  cached_dt_ = dt_s;
  cached_decay_ = std::exp(-dt_s * params_.resistance_ohm / params_.inductance_h);
  cached_dt_over_j_ = dt_s / params_.inertia_kg_m2;
}

void LegPlant::step(double dt_s, double duty, double external_leg_nm) {
  if (dt_s <= 0) return;
  duty = std::clamp(duty, 0.0, 1.0);
  if (mode_ == Mode::ideal) {
    // Exactly 2*pi*F*duty rad/s: no lag, no noise; the caller's zero-order hold is the only discretisation.
    angle_rad_ = wrap_angle(angle_rad_ + speed_scale_ * kTwoPi * ideal_hz_ * duty * dt_s);
    return;
  }
  const LegParams& p = params_;
  // Electrical part, exact for a constant speed over the step.
  if (dt_s != cached_dt_) refresh_step_constants(dt_s);
  const double i_ss = (duty * p.supply_v - p.ke_v_s_per_rad * motor_w_) / p.resistance_ohm;
  current_a_ = i_ss + (current_a_ - i_ss) * cached_decay_;

  // Mechanical part: loads opposing the motion are friction-like (they never drive the leg);
  // the external torque (spring) is signed.
  const double g = p.gear_ratio;
  // Without a spring the torque is zero and zero divided by G is itself: no division.
  const double external_motor_nm = external_leg_nm == 0.0 ? external_leg_nm : external_leg_nm / g;
  const double drive_nm = p.ke_v_s_per_rad * current_a_ + external_motor_nm;
  const double resist_nm = touching_floor() ? resist_stance_nm_ : resist_swing_nm_;
  const double w0 = motor_w_;
  double w1;
  if (w0 == 0.0) {
    // Stuck: breaks away only if the drive beats static friction plus load.
    if (std::fabs(drive_nm) <= p.static_nm + resist_nm) {
      // Still stuck: the angle cannot move either (it would add 0 to an angle already in range).
      motor_w_ = 0.0;
      return;
    } else {
      const double sgn = drive_nm > 0 ? 1.0 : -1.0;
      w1 = cached_dt_over_j_ * (drive_nm - sgn * (p.coulomb_nm + resist_nm));
    }
  } else {
    const double sgn = w0 > 0 ? 1.0 : -1.0;
    const double net = drive_nm - p.viscous_nm_s * w0 - sgn * (p.coulomb_nm + resist_nm);
    w1 = w0 + cached_dt_over_j_ * net;
    if ((w1 > 0) != (w0 > 0)) w1 = 0.0;  // friction stops the shaft; it cannot reverse it
  }
  motor_w_ = w1;
  angle_rad_ = wrap_angle(angle_rad_ + speed_scale_ * 0.5 * (w0 + w1) / g * dt_s);
}

}  // namespace sg::sim
