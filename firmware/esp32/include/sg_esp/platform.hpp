// Start-up steps shared by both images, in the order ESP-NOW needs them (NVS,
// netif, default event loop, Wi-Fi started in station mode, then the channel;
// ESP-IDF's ESP-NOW guide). They return errors; only the main files abort.
#pragma once

#include <cstdint>

#include "esp_err.h"

namespace sg::esp {

/// nvs_flash_init; erases and retries when the partition is full or was
/// written by a newer NVS version (the data is then lost, by design of NVS).
esp_err_t nvs_start();

/// Wi-Fi in station mode, RAM-only config, fixed channel, no power save (a
/// sleeping modem misses ESP-NOW frames). Call after nvs_start().
esp_err_t wifi_start_for_espnow(uint8_t channel);

}  // namespace sg::esp
