// esp_err_t stays inside firmware/esp32: this is the one place where a driver
// error becomes the core's Status.
#pragma once

#include "esp_err.h"
#include "sg/proto/status.hpp"

namespace sg::esp {

/// Maps an ESP-IDF error to the Status the core understands. Anything that is
/// not a timeout is a hardware interface failure from the core's point of view.
inline Status to_status(esp_err_t err) {
  if (err == ESP_OK) return Status::ok;
  if (err == ESP_ERR_TIMEOUT) return Status::timeout;
  return Status::io_error;
}

}  // namespace sg::esp
