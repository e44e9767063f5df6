// sg::Radio on ESP-NOW broadcast. Frames are opaque here: the core seals and
// checks them. Wi-Fi must already be started in station mode on the channel
// (see wifi_start_for_espnow in platform.hpp).
//
// Threading: ESP-NOW calls our callbacks in the Wi-Fi task (priority 23).
// They only copy into fixed rings / set flags; everything else happens in
// the control task through send(), receive() and radio_pump().
#pragma once

#include <cstddef>
#include <cstdint>

#include "esp_err.h"
#include "sg/hal.hpp"

namespace sg::esp {

inline constexpr size_t kRadioMaxFrame = 250;  // ESP-NOW v1 payload limit (schema max_radio)
inline constexpr size_t kRadioRxSlots = 16;
inline constexpr size_t kRadioTxSlots = 8;

struct RadioConfig {
  /// A frame handed to esp_now_send whose send callback has not come after
  /// this long is considered lost, so the queue keeps moving.
  uint32_t send_timeout_us = 20000;
};

struct RadioStats {
  uint32_t rx_frames;
  uint32_t rx_dropped_full;
  uint32_t rx_dropped_oversize;
  uint32_t tx_frames;
  uint32_t tx_rejected_full;
  uint32_t tx_send_errors;   ///< esp_now_send refused a frame (dropped)
  uint32_t tx_status_fail;   ///< send callback reported failure
  uint32_t tx_timeouts;
};

struct EspNowRadio;
using RadioHandle = EspNowRadio*;

/// esp_now_init, both callbacks, broadcast peer. Only one radio may exist
/// (ESP-NOW callbacks carry no context pointer).
esp_err_t radio_create(const RadioConfig& config, RadioHandle* ret);
esp_err_t radio_delete(RadioHandle radio);
Radio& radio_interface(RadioHandle radio);
/// Hands the next queued frame to ESP-NOW once the previous one is confirmed.
/// Call it from the control loop (send() calls it too).
void radio_pump(RadioHandle radio);
RadioStats radio_stats(RadioHandle radio);

}  // namespace sg::esp
