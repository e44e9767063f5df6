// Coordinator image: the host's serial link, ESP-NOW to every module, and the
// control tick from a periodic esp_timer that only wakes the control task.
#include <new>

#include "apps.hpp"
#include "esp_heap_caps.h"
#include "esp_log.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "sg_esp/board_pins.hpp"
#include "sg_esp/platform.hpp"

namespace {
const char* const kTag = "sg_coordinator";  // this file's log tag
}

namespace sg::esp {

// The whole coordinator is one allocation; its chip's budget (sg/capacity.hpp)
// is what a board can offer as one free block with Wi-Fi running.
static_assert(sizeof(Coordinator) <= capacity::kActive.coordinator_budget_bytes ||
                  capacity::kActive.coordinator_budget_bytes == 0,
              "the coordinator object outgrows this chip's budget: lower its max_edges in sg/capacity.hpp");

esp_err_t coordinator_app_create(CoordinatorApp* app) {
  if (app == nullptr) return ESP_ERR_INVALID_ARG;
  // The coordinator holds two graph-table blobs and the edge arrays (about
  // 17 bytes per edge of capacity); allocate it before Wi-Fi fragments the heap.
  CoordinatorConfig config;
  config.role = proto::Role::coordinator;
  config.firmware_version = "sg-esp32 coordinator";
  void* storage = ::operator new(sizeof(Coordinator), std::nothrow);
  if (storage == nullptr) {
    ESP_LOGE(kTag, "coordinator needs %u bytes, largest free block is %u", static_cast<unsigned>(sizeof(Coordinator)),
             static_cast<unsigned>(heap_caps_get_largest_free_block(MALLOC_CAP_8BIT)));
    return ESP_ERR_NO_MEM;
  }
  esp_err_t err = nvs_start();
  if (err == ESP_OK) err = store_create(StoreConfig{}, &app->store);
  if (err == ESP_OK) err = wifi_start_for_espnow(SG_RADIO_CHANNEL);
  if (err == ESP_OK) err = radio_create(RadioConfig{}, &app->radio);
  if (err == ESP_OK) err = serial_create(default_serial_config(), &app->serial);
  if (err != ESP_OK) {
    ::operator delete(storage);
    return err;
  }
  app->coordinator = new (storage) Coordinator(config, app->clock, radio_interface(app->radio),
                                               serial_link(app->serial), store_interface(app->store));
  (void)log_status(app->coordinator->begin(), "coordinator begin");
  return ESP_OK;
}

esp_err_t coordinator_app_start_ticks(CoordinatorApp& app, TaskHandle_t task) {
  TickTimerConfig tick_config;
  tick_config.period_us = app.coordinator->tick_period_us();
  tick_config.task = task;
  return tick_timer_create(tick_config, &app.tick);
}

void coordinator_app_step(CoordinatorApp& app) {
  Coordinator& c = *app.coordinator;
  c.poll();
  if (app.clock.now_us() >= c.next_tick_us()) {
    c.tick();
    // set_tick from the host takes effect in the core; follow it here.
    if (app.tick != nullptr) (void)tick_timer_set_period(app.tick, c.tick_period_us());
  }
  radio_pump(app.radio);
}

}  // namespace sg::esp

#ifndef SG_APP_UNDER_TEST
namespace {

void coordinator_control_task(void* arg) {
  auto* app = static_cast<sg::esp::CoordinatorApp*>(arg);
  sg::esp::abort_on_error(sg::esp::watchdog_watch_this_task(), "watch control task");
  sg::esp::abort_on_error(sg::esp::coordinator_app_start_ticks(*app, xTaskGetCurrentTaskHandle()), "tick timer");
  for (;;) {
    // Woken by the tick timer, or after the poll interval for serial/radio.
    (void)ulTaskNotifyTake(pdTRUE, pdMS_TO_TICKS(sg::esp::kPollIntervalMs));
    sg::esp::coordinator_app_step(*app);
    (void)sg::esp::watchdog_feed();
  }
}

}  // namespace

extern "C" void app_main(void) {
  static sg::esp::CoordinatorApp app;
  sg::esp::abort_on_error(sg::esp::coordinator_app_create(&app), "coordinator drivers");
  sg::esp::abort_on_error(sg::esp::watchdog_configure(sg::esp::WatchdogConfig{}), "task watchdog");
  ESP_LOGI(kTag, "coordinator image up; serial link takes over the console");
  sg::esp::silence_console_logs();
  TaskHandle_t task = nullptr;
  if (xTaskCreatePinnedToCore(coordinator_control_task, "sg_coord", sg::esp::kControlStackBytes, &app,
                              sg::esp::kControlPriority, &task, sg::esp::kControlCore) != pdPASS) {
    sg::esp::abort_on_error(ESP_ERR_NO_MEM, "control task");
  }
}
#endif
