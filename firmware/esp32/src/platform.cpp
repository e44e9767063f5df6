#include "sg_esp/platform.hpp"

#include "esp_event.h"
#include "esp_netif.h"
#include "esp_wifi.h"
#include "nvs_flash.h"
#include "sg_esp/esp_status.hpp"

namespace sg::esp {
namespace {
const char* const kTag = "sg_platform";
}

esp_err_t nvs_start() {
  const esp_err_t err = nvs_flash_init();
  if (err == ESP_ERR_NVS_NO_FREE_PAGES || err == ESP_ERR_NVS_NEW_VERSION_FOUND) {
    // A full or newer-format partition is expected after an update: start it afresh.
    ESP_LOGW(kTag, "nvs_flash_init: %s, erasing the NVS partition", esp_err_to_name(err));
    SG_ESP_RETURN_ON_ERROR(kTag, nvs_flash_erase());
    return SG_ESP_CHECKED(kTag, nvs_flash_init());
  }
  return log_if_failed(kTag, "nvs_flash_init()", err);
}

esp_err_t wifi_start_for_espnow(uint8_t channel) {
  if (channel < 1 || channel > 13) return ESP_ERR_INVALID_ARG;
  SG_ESP_RETURN_ON_ERROR(kTag, esp_netif_init());
  const esp_err_t err = esp_event_loop_create_default();
  if (err != ESP_OK && err != ESP_ERR_INVALID_STATE) {  // already created is fine
    return log_if_failed(kTag, "esp_event_loop_create_default()", err);
  }
  const wifi_init_config_t init = WIFI_INIT_CONFIG_DEFAULT();
  SG_ESP_RETURN_ON_ERROR(kTag, esp_wifi_init(&init));
  SG_ESP_RETURN_ON_ERROR(kTag, esp_wifi_set_storage(WIFI_STORAGE_RAM));
  SG_ESP_RETURN_ON_ERROR(kTag, esp_wifi_set_mode(WIFI_MODE_STA));
  SG_ESP_RETURN_ON_ERROR(kTag, esp_wifi_start());
  // The channel can only be set once Wi-Fi runs.
  SG_ESP_RETURN_ON_ERROR(kTag, esp_wifi_set_channel(channel, WIFI_SECOND_CHAN_NONE));
  return SG_ESP_CHECKED(kTag, esp_wifi_set_ps(WIFI_PS_NONE));
}

}  // namespace sg::esp
