// The two images, as objects the main files (and host tests) can build and
// step. app_main in module_main.cpp / coordinator_main.cpp creates one of
// these at start-up and loops over its step function in the control task.
#pragma once

#include <cstdint>

#include "esp_err.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "sg/coordinator.hpp"
#include "sg/module.hpp"
#include "sg_esp/encoder_as5600.hpp"
#include "sg_esp/encoder_pcnt.hpp"
#include "sg_esp/pwm_mcpwm.hpp"
#include "sg_esp/radio_espnow.hpp"
#include "sg_esp/serial_port.hpp"
#include "sg_esp/store_nvs.hpp"
#include "sg_esp/timing.hpp"
#include "soc/soc_caps.h"

namespace sg::esp {

/// Control-task parameters shared by both images.
inline constexpr uint32_t kControlStackBytes = 8192;
inline constexpr UBaseType_t kControlPriority = 10;  // below esp_timer (22) and Wi-Fi (23)
inline constexpr BaseType_t kControlCore = SOC_CPU_CORES_NUM > 1 ? 1 : 0;  // away from Wi-Fi on core 0
inline constexpr uint32_t kPollIntervalMs = 2;  // coordinator: poll at least every ~5 ms

struct ModuleApp {
  EspClock clock;
  PwmHandle pwm = nullptr;
  PcntEncoderHandle pcnt = nullptr;
  As5600EncoderHandle as5600 = nullptr;
  EncoderInput* encoder = nullptr;
  RadioHandle radio = nullptr;
  SerialHandle serial = nullptr;
  StoreHandle store = nullptr;
  Module* module = nullptr;
};

/// NVS, Wi-Fi/ESP-NOW, drivers, then Module::begin. A failed begin (corrupt
/// record) is logged, not fatal: the module stays disarmed and can be
/// re-provisioned over serial. Driver failures are returned.
esp_err_t module_app_create(ModuleApp* app);
/// One pass of the module's 1 ms loop: radio in, outputs/fail-safe/reports,
/// provisioning over serial, radio out.
void module_app_step(ModuleApp& app);

struct CoordinatorApp {
  EspClock clock;
  RadioHandle radio = nullptr;
  SerialHandle serial = nullptr;
  StoreHandle store = nullptr;
  Coordinator* coordinator = nullptr;
  TickTimerHandle tick = nullptr;
};

esp_err_t coordinator_app_create(CoordinatorApp* app);
/// Starts the periodic tick timer that wakes `task` (the control task).
esp_err_t coordinator_app_start_ticks(CoordinatorApp& app, TaskHandle_t task);
/// One pass of the control loop: serial/radio in, the tick when due, the
/// timer re-timed when the host changed the tick period, radio out.
void coordinator_app_step(CoordinatorApp& app);

// ---- shared helpers (app_support.cpp)
PwmConfig default_pwm_config();
PcntEncoderConfig default_pcnt_config();
As5600EncoderConfig default_as5600_config();
SerialConfig default_serial_config();
/// Logs a core Status that is not ok; returns true if it was ok.
bool log_status(Status status, const char* what);
/// Main files only: logs what failed and aborts (the chip then reboots).
void abort_on_error(esp_err_t err, const char* what);
/// The console shares the protocol's port: silence ESP-IDF logging once the
/// serial link carries frames.
void silence_console_logs();

}  // namespace sg::esp
