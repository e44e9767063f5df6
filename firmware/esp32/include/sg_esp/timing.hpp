// Time on the chip: sg::Clock from esp_timer, the control tick from an
// esp_timer periodic callback (microsecond exact; FreeRTOS ticks would round
// 75 ms), and the task watchdog that guards the control task.
#pragma once

#include <cstdint>

#include "esp_err.h"
#include "esp_timer.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "sg/hal.hpp"

namespace sg::esp {

/// esp_timer_get_time: microseconds since boot, monotonic, 1 us resolution.
/// Defined inline (no key function), so code built with RTTI, such as a
/// sanitizer build of the tests, gets its type info although the glue
/// itself is built with -fno-rtti like ESP-IDF.
class EspClock final : public Clock {
 public:
  uint64_t now_us() const override { return static_cast<uint64_t>(esp_timer_get_time()); }
};

struct TickTimerConfig {
  uint64_t period_us = 75000;      ///< the paper's control tick
  TaskHandle_t task = nullptr;     ///< notified once per period
};

struct TickTimer;
using TickTimerHandle = TickTimer*;

/// Creates and starts a periodic esp_timer whose callback (esp_timer task,
/// priority 22) does nothing but xTaskNotifyGive(task). The control task
/// waits with ulTaskNotifyTake.
esp_err_t tick_timer_create(const TickTimerConfig& config, TickTimerHandle* ret);
/// Changes the period (the next expiry is period_us from now).
esp_err_t tick_timer_set_period(TickTimerHandle timer, uint64_t period_us);
uint64_t tick_timer_period_us(TickTimerHandle timer);
esp_err_t tick_timer_delete(TickTimerHandle timer);

struct WatchdogConfig {
  uint32_t timeout_ms = 1000;   ///< > 10 x the longest tick (100 ms)
  bool trigger_panic = true;    ///< reset the chip: the bridge enable pin drops with it
};

/// Re-configures the task watchdog that ESP-IDF already started at boot
/// (esp_task_wdt_init would fail with ESP_ERR_INVALID_STATE). Only if the
/// image was built with CONFIG_ESP_TASK_WDT_INIT=n is it initialised here.
esp_err_t watchdog_configure(const WatchdogConfig& config);
/// Subscribes the calling task; it must then call watchdog_feed() every tick.
esp_err_t watchdog_watch_this_task();
esp_err_t watchdog_feed();

}  // namespace sg::esp
