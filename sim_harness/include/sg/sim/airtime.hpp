// How long one ESP-NOW frame occupies the 2.4 GHz channel, and the
// contention timing (slot, DIFS, contention window) of the PHY it is sent at.
//
// Every figure comes from the schema's AIR_* constants, which the host's
// closed-form model reads too; only the arithmetic that combines them lives
// here (IEEE 802.11 DSSS and ERP-OFDM PLCP rules).
//
// On air, a frame of L payload bytes is
//   PLCP preamble + PLCP header (or OFDM SIGNAL) + (MAC header, ESP-NOW
//   vendor framing, payload, FCS) at the PHY rate,
// DSSS: 192 us + ceil(8 * (L + 43) / rate) us (long preamble),
// OFDM: 20 us + 4 us * ceil((22 + 8 * (L + 43)) / bits_per_symbol) + 6 us
// signal extension, bits_per_symbol = 4 us * rate.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/proto/messages.hpp"

namespace sg::sim {

/// Contention timing of one PHY: carrier-sense slot, DIFS and the minimum
/// contention window (a backoff is drawn uniformly from 0..cw_min slots).
struct PhyTiming {
  uint32_t slot_us = 0;
  uint32_t difs_us = 0;
  uint32_t cw_min = 0;
};

/// True for the DSSS/CCK rates (1, 2, 5.5, 11 Mbit/s), false for OFDM.
bool phy_is_dsss(proto::PhyRate rate);
/// The PHY rate in kbit/s.
uint32_t phy_rate_kbps(proto::PhyRate rate);
/// Bytes on air around an ESP-NOW payload (MAC header, vendor framing, FCS).
uint32_t espnow_overhead_bytes();
/// Microseconds the channel is busy with one ESP-NOW frame carrying
/// `payload_bytes` (the frame the firmware hands to esp_now_send).
uint32_t frame_airtime_us(proto::PhyRate rate, size_t payload_bytes);
PhyTiming phy_timing(proto::PhyRate rate);
/// The PHY rate of a rate in Mbit/s (1, 2, 5.5, 11, 6, 9, 12, 18, 24, 36,
/// 48, 54); false for any other value.
bool phy_rate_from_mbps(double mbps, proto::PhyRate* out);

}  // namespace sg::sim
