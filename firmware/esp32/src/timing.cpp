#include "sg_esp/timing.hpp"

#include <new>

#include "esp_task_wdt.h"
#include "esp_timer.h"
#include "soc/soc_caps.h"

namespace sg::esp {

struct TickTimer {
  esp_timer_handle_t timer = nullptr;
  TaskHandle_t task = nullptr;
  uint64_t period_us = 0;
};

namespace {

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
  esp_err_t err = esp_timer_create(&args, &tick->timer);
  if (err == ESP_OK) {
    err = esp_timer_start_periodic(tick->timer, config.period_us);
    if (err != ESP_OK) (void)esp_timer_delete(tick->timer);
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
  const esp_err_t err = esp_timer_restart(timer->timer, period_us);  // keeps it periodic (IDF >= 5.1)
  if (err == ESP_OK) timer->period_us = period_us;
  return err;
}

uint64_t tick_timer_period_us(TickTimerHandle timer) { return timer->period_us; }

esp_err_t tick_timer_delete(TickTimerHandle timer) {
  if (timer == nullptr) return ESP_ERR_INVALID_ARG;
  (void)esp_timer_stop(timer->timer);
  const esp_err_t err = esp_timer_delete(timer->timer);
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
  esp_err_t err = esp_task_wdt_reconfigure(&wdt);
  if (err == ESP_ERR_INVALID_STATE) err = esp_task_wdt_init(&wdt);  // TWDT not started at boot
  return err;
}

esp_err_t watchdog_watch_this_task() { return esp_task_wdt_add(nullptr); }

esp_err_t watchdog_feed() { return esp_task_wdt_reset(); }

}  // namespace sg::esp
