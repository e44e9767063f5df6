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
#include "esp_wifi_types.h"
#include "sg/hal.hpp"
#include "sg/proto/messages.hpp"

namespace sg::esp {

inline constexpr size_t kRadioMaxFrame = 250;  // ESP-NOW v1 payload limit (schema max_radio)
inline constexpr size_t kRadioRxSlots = 16;
inline constexpr size_t kRadioTxSlots = 8;

// The ESP-NOW PHY rate, as the schema's phy_rate value (802.11 Supported
// Rates units of 500 kbit/s): 2 = 1 Mbit/s (the default), 22 = 11 Mbit/s,
// 12 = 6 Mbit/s OFDM, 48 = 24 Mbit/s, 108 = 54 Mbit/s. Set it with
// -DSG_RADIO_PHY_RATE=... in build_flags, the same on every device.
#ifndef SG_RADIO_PHY_RATE
#define SG_RADIO_PHY_RATE 2
#endif

struct RadioConfig {
  /// A frame handed to esp_now_send whose send callback has not come after
  /// this long is considered lost, so the queue keeps moving.
  uint32_t send_timeout_us = 20000;
  /// PHY rate of every frame (set on the broadcast peer). ESP-NOW's own
  /// default is 1 Mbit/s; faster rates carry more modules per tick but
  /// reach less far (see sim_harness/AIRTIME.md).
  proto::PhyRate phy_rate = static_cast<proto::PhyRate>(SG_RADIO_PHY_RATE);
};

/// The ESP-IDF rate and PHY mode of a schema PHY rate (DSSS rates with the
/// long preamble, as the emulator's airtime model times them); false for a
/// value that is no schema rate.
bool wifi_rate_of(proto::PhyRate rate, wifi_phy_rate_t* wifi_rate, wifi_phy_mode_t* mode);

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

/// esp_now_init, both callbacks, broadcast peer and its PHY rate. Only one
/// radio may exist (ESP-NOW callbacks carry no context pointer). A PHY rate
/// that is no schema rate is refused before ESP-NOW is touched.
esp_err_t radio_create(const RadioConfig& config, RadioHandle* ret);
esp_err_t radio_delete(RadioHandle radio);
Radio& radio_interface(RadioHandle radio);
/// Hands the next queued frame to ESP-NOW once the previous one is confirmed.
/// Call it from the control loop (send() calls it too).
void radio_pump(RadioHandle radio);
RadioStats radio_stats(RadioHandle radio);

}  // namespace sg::esp
