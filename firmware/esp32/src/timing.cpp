#include "sg_esp/timing.hpp"

#include <new>

#include "esp_task_wdt.h"
#include "esp_timer.h"
#include "sg_esp/esp_status.hpp"
#include "soc/soc_caps.h"

namespace sg::esp {

struct TickTimer {
  esp_timer_handle_t timer = nullptr;
  TaskHandle_t task = nullptr;
  uint64_t period_us = 0;
};

namespace {

const char* const kTag = "sg_timing";

// esp_timer task context: must not block, so it only wakes the control task.
void on_tick(void* arg) {
  auto* tick = static_cast<TickTimer*>(arg);
  (void)xTaskNotifyGive(tick->task);
}

}  // namespace

esp_err_t tick_timer_create(const TickTimerConfig& config, TickTimerHandle* ret) {
  if (ret == nullptr || config.task == nullptr || config.period_us == 0) return ESP_ERR_INVALID_ARG;
  auto* tick = new (std::nothrow) TickTimer();
  if (tick == nullptr) return ESP_ERR_NO_MEM;
  tick->task = config.task;
  tick->period_us = config.period_us;

  esp_timer_create_args_t args = {};
  args.callback = on_tick;
  args.arg = tick;
  args.dispatch_method = ESP_TIMER_TASK;
  args.name = "sg_tick";
  // After a stall, run one catch-up tick rather than a burst of them.
  args.skip_unhandled_events = true;
  esp_err_t err = SG_ESP_CHECKED(kTag, esp_timer_create(&args, &tick->timer));
  if (err == ESP_OK) {
    err = SG_ESP_CHECKED(kTag, esp_timer_start_periodic(tick->timer, config.period_us));
    if (err != ESP_OK) (void)SG_ESP_CHECKED(kTag, esp_timer_delete(tick->timer));
  }
  if (err != ESP_OK) {
    delete tick;
    return err;
  }
  *ret = tick;
  return ESP_OK;
}

esp_err_t tick_timer_set_period(TickTimerHandle timer, uint64_t period_us) {
  if (timer == nullptr || period_us == 0) return ESP_ERR_INVALID_ARG;
  if (period_us == timer->period_us) return ESP_OK;
  // Keeps it periodic (ESP-IDF >= 5.1).
  const esp_err_t err = SG_ESP_CHECKED(kTag, esp_timer_restart(timer->timer, period_us));
  if (err == ESP_OK) timer->period_us = period_us;
  return err;
}

uint64_t tick_timer_period_us(TickTimerHandle timer) { return timer->period_us; }

esp_err_t tick_timer_delete(TickTimerHandle timer) {
  if (timer == nullptr) return ESP_ERR_INVALID_ARG;
  (void)SG_ESP_CHECKED(kTag, esp_timer_stop(timer->timer));
  const esp_err_t err = SG_ESP_CHECKED(kTag, esp_timer_delete(timer->timer));
  delete timer;
  return err;
}

esp_err_t watchdog_configure(const WatchdogConfig& config) {
  esp_task_wdt_config_t wdt = {};
  wdt.timeout_ms = config.timeout_ms;
  // Keep watching the idle task of every core, as the default TWDT does for
  // core 0: a control task that never yields starves it and trips the dog.
  wdt.idle_core_mask = (1u << SOC_CPU_CORES_NUM) - 1u;
  wdt.trigger_panic = config.trigger_panic;
  const esp_err_t err = esp_task_wdt_reconfigure(&wdt);
  // Not started at boot (CONFIG_ESP_TASK_WDT_INIT=n): start it here instead.
  if (err == ESP_ERR_INVALID_STATE) return SG_ESP_CHECKED(kTag, esp_task_wdt_init(&wdt));
  return log_if_failed(kTag, "esp_task_wdt_reconfigure(&wdt)", err);
}

esp_err_t watchdog_watch_this_task() { return SG_ESP_CHECKED(kTag, esp_task_wdt_add(nullptr)); }

esp_err_t watchdog_feed() { return SG_ESP_CHECKED(kTag, esp_task_wdt_reset()); }

}  // namespace sg::esp
