// sg::PwmOutput on the MCPWM peripheral: one timer (20 MHz, 2000 ticks, count
// up: 10 kHz) shared by two operators, one per leg. Each leg's comparator is
// shadowed and loaded at timer-equals-zero; its generator(s) go HIGH at
// timer empty and LOW on compare, so duty = cmp / 2000.
#pragma once

#include <cstdint>

#include "esp_err.h"
#include "sg/hal.hpp"

namespace sg::esp {

/// How a leg's H-bridge is wired.
enum class BridgeMode : uint8_t {
  /// Two PWM-capable inputs (DRV8833, TB6612 IN1/IN2, L298 IN1/IN2): the
  /// driven input carries PWM, the other is forced LOW (drive/coast).
  in1_in2 = 0,
  /// One PWM input plus a direction pin (DRV8871-style PWM/DIR, MD10C, ...).
  pwm_dir = 1,
};

struct PwmLegPins {
  int in1_gpio;      ///< IN1 (in1_in2) or PWM (pwm_dir)
  int in2_gpio;      ///< IN2 (in1_in2) or DIR (pwm_dir); -1 if not wired
  bool reverse;      ///< run this leg's motor the other way (mirror-mounted)
};

struct PwmConfig {
  int group_id = 0;                  ///< MCPWM group; both legs share its timer
  BridgeMode mode = BridgeMode::in1_in2;
  PwmLegPins left{};
  PwmLegPins right{};
  int enable_gpio = -1;              ///< bridge enable/standby pin driven HIGH, -1 if none
  uint32_t resolution_hz = 20000000; ///< timer tick rate (paper: 20 MHz)
  uint32_t period_ticks = 2000;      ///< TOP: 2000 ticks = 10 kHz
};

/// Opaque driver object, like an ESP-IDF handle.
struct McpwmPwm;
using PwmHandle = McpwmPwm*;

/// Builds and starts the PWM (both comparators at 0) in the call order that
/// works on ESP-IDF 5.x and 6.0. Allocates once, at start-up.
esp_err_t pwm_create(const PwmConfig& config, PwmHandle* ret);
/// Stops the timer and releases every MCPWM object.
esp_err_t pwm_delete(PwmHandle pwm);
/// The core-facing interface of the driver (valid until pwm_delete).
PwmOutput& pwm_output(PwmHandle pwm);

}  // namespace sg::esp
