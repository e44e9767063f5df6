// One leg: a brushed DC motor behind an H-bridge, a gearbox, a C-shaped leg.
//
// The H-bridge is driven at 10 kHz with duty = cmp / TOP; the electrical time
// constant (L/R ~ 0.1 ms) is comparable to the PWM period, so the model uses
// the period-averaged voltage duty * V (slow-decay / braking H-bridge: the
// motor is shorted while the output is LOW, which keeps speed linear in duty).
// Electrical:  L di/dt = duty*V - R i - Ke w        (integrated exactly, w held)
// Mechanical:  J dw/dt = Kt i - b w - tau_c sgn(w) - tau_load   (stick-slip)
// Leg angle:   d(theta)/dt = speed_scale * w / G
// The Coulomb friction makes the dead zone: below duty = tau_c R / (Kt V) the
// leg does not turn; above it the steady speed is linear in duty. Parameters
// are derived from design targets (see PLANT.md) and spread per leg by a seed.
#pragma once

#include <cstdint>

#include "sg/sim/rng.hpp"

namespace sg::sim {

/// Design targets from which the nominal motor parameters are derived.
struct MotorDesign {
  double supply_v = 3.7;               ///< one LiPo cell
  double resistance_ohm = 10.0;        ///< armature resistance
  double inductance_h = 1.0e-3;        ///< armature inductance (L/R = 0.1 ms)
  double gear_ratio = 30.0;            ///< motor turns per leg turn
  double dead_zone_duty = 0.25;        ///< duty below which a leg does not turn
  double ref_duty = 0.5;               ///< duty of the reference point (cmp 1000)
  double ref_freq_hz = 2.0;            ///< leg revolutions per second at ref_duty
  double viscous_share = 0.1;          ///< b / (Kt Ke / R): viscous vs back-EMF damping
  double mech_time_constant_s = 0.025; ///< J / (b + Kt Ke / R)
  double static_over_coulomb = 1.08;   ///< breakaway torque / running Coulomb torque
};

/// Physical parameters of one leg, motor side (SI units).
struct LegParams {
  double supply_v = 0;
  double resistance_ohm = 0;
  double inductance_h = 0;
  double ke_v_s_per_rad = 0;  ///< back-EMF constant, equal to the torque constant Kt
  double gear_ratio = 1;
  double viscous_nm_s = 0;    ///< b
  double coulomb_nm = 0;      ///< running friction
  double static_nm = 0;       ///< breakaway friction
  double inertia_kg_m2 = 0;   ///< rotor plus reflected gearbox and leg
};

/// Relative standard deviations of the per-leg manufacturing spread.
struct LegSpread {
  double resistance = 0.03;
  double ke = 0.03;
  double coulomb = 0.095;
  double viscous = 0.10;
  double inertia = 0.05;
};

/// Floor contact of a C-shaped leg: it touches the ground while its angle is
/// within the stance arc, and the ground then loads it.
struct FloorContact {
  bool enabled = false;
  double stance_center_rad = 3.141592653589793;  ///< leg pointing down
  double stance_width_rad = 2.0943951023931953;  ///< 120 degrees
  double load_nm = 0.002;                        ///< at the leg (full-duty stall is ~0.025 N*m)
};

LegParams nominal_leg_params(const MotorDesign& design);
/// Nominal parameters with each one multiplied by (1 + sigma * normal()), clamped positive.
LegParams spread_leg_params(const LegParams& nominal, const LegSpread& spread, Rng& rng);

/// Steady free-running leg frequency (Hz) of these parameters at a duty, from
/// the closed-form steady state of the equations above (no floor contact).
double steady_leg_freq_hz(const LegParams& p, double duty);

/// A leg being integrated in time.
class LegPlant {
 public:
  enum class Mode : uint8_t { realistic, ideal };

  /// Realistic leg with these parameters.
  explicit LegPlant(const LegParams& params);
  /// Ideal leg: angular velocity exactly 2*pi*ideal_hz*duty.
  static LegPlant ideal(double ideal_hz);

  /// Advances by dt_s with this duty (0..1) and an external torque at the leg
  /// (N*m, positive drives forward; e.g. the backbone spring).
  void step(double dt_s, double duty, double external_leg_nm = 0.0);

  double angle_rad() const { return angle_rad_; }  ///< wrapped to [0, 2*pi)
  double leg_speed_rad_s() const;
  double current_a() const { return current_a_; }
  bool touching_floor() const;
  Mode mode() const { return mode_; }
  const LegParams& params() const { return params_; }

  void set_angle_rad(double a);
  void set_speed_scale(double s) { speed_scale_ = s; }
  void set_extra_load_nm(double nm) {
    extra_load_nm_ = nm;
    refresh_motor_loads();
  }
  void set_floor_contact(const FloorContact& c) {
    floor_ = c;
    refresh_motor_loads();
  }
  const FloorContact& floor_contact() const { return floor_; }

 private:
  LegPlant() = default;
  void refresh_motor_loads();
  void refresh_step_constants(double dt_s);

  Mode mode_ = Mode::realistic;
  LegParams params_{};
  double ideal_hz_ = 0;
  double speed_scale_ = 1.0;
  double extra_load_nm_ = 0.0;
  FloorContact floor_{};

  double angle_rad_ = 0;     // leg angle in [0, 2*pi)
  double motor_w_ = 0;       // motor shaft rad/s
  double current_a_ = 0;
  // The load seen at the motor, swing and stance, computed when the load
  // changes rather than divided again on every step; the values are those
  // the step would compute, so the results do not move by a bit.
  double resist_swing_nm_ = 0;
  double resist_stance_nm_ = 0;
  // exp(-dt R / L) and dt / J for the last dt: steps are mostly equal, and
  // the exponential and the division are the costliest operations of a step.
  double cached_dt_ = -1;
  double cached_decay_ = 0;
  double cached_dt_over_j_ = 0;
};

}  // namespace sg::sim
