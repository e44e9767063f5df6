// esp_err_t stays inside firmware/esp32: this is the one place where a driver
// error becomes the core's Status, and where a failed ESP-IDF call is logged.
#pragma once

#include "esp_err.h"
#include "esp_log.h"
#include "sg/proto/status.hpp"

namespace sg::esp {

/// Maps an ESP-IDF error to the Status the core understands. Anything that is
/// not a timeout is a hardware interface failure from the core's point of view.
inline Status to_status(esp_err_t err) {
  if (err == ESP_OK) return Status::ok;
  if (err == ESP_ERR_TIMEOUT) return Status::timeout;
  return Status::io_error;
}

/// Logs a failed ESP-IDF call as "<call> failed: <error name>" under `tag`
/// (each glue file has its own), then hands the error back unchanged. A boot
/// that aborts therefore names the driver call that failed, not only the
/// start-up step around it. ESP-IDF's own ESP_RETURN_ON_ERROR logs neither the
/// error's name nor anything at all when the project silences its checks, and
/// cannot run clean-up before returning; hence our own.
inline esp_err_t log_if_failed(const char* tag, const char* call, esp_err_t err) {
  if (err != ESP_OK) ESP_LOGE(tag, "%s failed: %s", call, esp_err_to_name(err));
  return err;
}

}  // namespace sg::esp

/// Runs an ESP-IDF call and logs it if it fails; evaluates to its esp_err_t.
#define SG_ESP_CHECKED(tag, call) ::sg::esp::log_if_failed((tag), #call, (call))

/// Runs an ESP-IDF call; if it fails, logs it and returns its error.
#define SG_ESP_RETURN_ON_ERROR(tag, call)                      \
  do {                                                         \
    const esp_err_t sg_call_err_ = SG_ESP_CHECKED(tag, call);  \
    if (sg_call_err_ != ESP_OK) return sg_call_err_;           \
  } while (0)
