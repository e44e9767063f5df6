// Module image: two legs (MCPWM + encoders), ESP-NOW to the coordinator,
// provisioning over serial. The control task runs the core's Module every
// millisecond; nothing else touches the drivers.
#include <new>

#include "apps.hpp"
#include "esp_log.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "sg_esp/board_pins.hpp"
#include "sg_esp/platform.hpp"

namespace {
const char* const kTag = "sg_module";  // this file's log tag
}

namespace sg::esp {

esp_err_t module_app_create(ModuleApp* app) {
  if (app == nullptr) return ESP_ERR_INVALID_ARG;
  esp_err_t err = nvs_start();
  if (err != ESP_OK) return err;
  StoreConfig store_config;
  err = store_create(store_config, &app->store);
  if (err != ESP_OK) return err;
  // Legs first, so they sit at 0 % while the rest starts.
  err = pwm_create(default_pwm_config(), &app->pwm);
  if (err != ESP_OK) return err;
#if SG_ENCODER_AS5600
  err = as5600_encoder_create(default_as5600_config(), &app->as5600);
  if (err != ESP_OK) return err;
  app->encoder = &as5600_encoder_input(app->as5600);
#else
  err = pcnt_encoder_create(default_pcnt_config(), &app->pcnt);
  if (err != ESP_OK) return err;
  app->encoder = &pcnt_encoder_input(app->pcnt);
#endif
  err = wifi_start_for_espnow(SG_RADIO_CHANNEL);
  if (err != ESP_OK) return err;
  RadioConfig radio_config;
  err = radio_create(radio_config, &app->radio);
  if (err != ESP_OK) return err;
  err = serial_create(default_serial_config(), &app->serial);
  if (err != ESP_OK) return err;

  ModuleConfig module_config;
  module_config.firmware_version = "sg-esp32 module";
  app->module = new (std::nothrow) Module(module_config, app->clock, pwm_output(app->pwm), *app->encoder,
                                          radio_interface(app->radio), store_interface(app->store));
  if (app->module == nullptr) return ESP_ERR_NO_MEM;
  (void)log_status(app->module->begin(), "module begin");
  return ESP_OK;
}

void module_app_step(ModuleApp& app) {
  app.module->poll();
  app.module->update();
  app.module->on_serial(serial_link(app.serial));
  radio_pump(app.radio);
}

}  // namespace sg::esp

#ifndef SG_APP_UNDER_TEST
namespace {

void module_control_task(void* arg) {
  auto* app = static_cast<sg::esp::ModuleApp*>(arg);
  sg::esp::abort_on_error(sg::esp::watchdog_watch_this_task(), "watch control task");
  for (;;) {
    sg::esp::module_app_step(*app);
    (void)sg::esp::watchdog_feed();
    vTaskDelay(1);  // 1 ms with CONFIG_FREERTOS_HZ=1000
  }
}

}  // namespace

extern "C" void app_main(void) {
  static sg::esp::ModuleApp app;
  sg::esp::abort_on_error(sg::esp::module_app_create(&app), "module drivers");
  sg::esp::abort_on_error(sg::esp::watchdog_configure(sg::esp::WatchdogConfig{}), "task watchdog");
  ESP_LOGI(kTag, "module image up; serial link takes over the console");
  sg::esp::silence_console_logs();
  TaskHandle_t task = nullptr;
  if (xTaskCreatePinnedToCore(module_control_task, "sg_module", sg::esp::kControlStackBytes, &app,
                              sg::esp::kControlPriority, &task, sg::esp::kControlCore) != pdPASS) {
    sg::esp::abort_on_error(ESP_ERR_NO_MEM, "control task");
  }
}
#endif
