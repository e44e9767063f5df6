#include "sg/sim/airtime.hpp"

#include <cmath>

namespace sg::sim {
namespace {
// The schema's rate values are the 802.11 Supported Rates units.
constexpr uint32_t kKbpsPerUnit = 500;

uint32_t units(proto::PhyRate rate) { return static_cast<uint32_t>(rate); }
uint32_t div_ceil(uint64_t a, uint64_t b) { return static_cast<uint32_t>((a + b - 1) / b); }

constexpr proto::PhyRate kRates[] = {
    proto::PhyRate::dsss_1m,  proto::PhyRate::dsss_2m,  proto::PhyRate::dsss_5m5, proto::PhyRate::dsss_11m,
    proto::PhyRate::ofdm_6m,  proto::PhyRate::ofdm_9m,  proto::PhyRate::ofdm_12m, proto::PhyRate::ofdm_18m,
    proto::PhyRate::ofdm_24m, proto::PhyRate::ofdm_36m, proto::PhyRate::ofdm_48m, proto::PhyRate::ofdm_54m,
};
}  // namespace

bool phy_is_dsss(proto::PhyRate rate) {
  return rate == proto::PhyRate::dsss_1m || rate == proto::PhyRate::dsss_2m || rate == proto::PhyRate::dsss_5m5 ||
         rate == proto::PhyRate::dsss_11m;
}

uint32_t phy_rate_kbps(proto::PhyRate rate) { return units(rate) * kKbpsPerUnit; }

uint32_t espnow_overhead_bytes() {
  return proto::kAirMacHeaderBytes + proto::kAirEspnowVendorBytes + proto::kAirFcsBytes;
}

uint32_t frame_airtime_us(proto::PhyRate rate, size_t payload_bytes) {
  const uint64_t bits = 8u * (static_cast<uint64_t>(payload_bytes) + espnow_overhead_bytes());
  if (phy_is_dsss(rate)) {
    // bits / (units * 0.5 Mbit/s) microseconds, rounded up to whole microseconds.
    return proto::kAirDsssLongPreambleUs + proto::kAirDsssLongHeaderUs + div_ceil(2 * bits, units(rate));
  }
  const uint64_t bits_per_symbol = 2u * units(rate);  // 4 us * rate
  const uint32_t symbols = div_ceil(proto::kAirOfdmServiceTailBits + bits, bits_per_symbol);
  return proto::kAirOfdmPreambleUs + proto::kAirOfdmSignalUs + symbols * proto::kAirOfdmSymbolUs +
         proto::kAirOfdmSignalExtensionUs;
}

PhyTiming phy_timing(proto::PhyRate rate) {
  PhyTiming t;
  const bool dsss = phy_is_dsss(rate);
  t.slot_us = dsss ? proto::kAirDsssSlotUs : proto::kAirOfdmSlotUs;
  t.difs_us = proto::kAirSifsUs + 2 * t.slot_us;
  t.cw_min = dsss ? proto::kAirDsssCwMin : proto::kAirOfdmCwMin;
  return t;
}

bool phy_rate_from_mbps(double mbps, proto::PhyRate* out) {
  if (!std::isfinite(mbps)) return false;
  for (proto::PhyRate r : kRates) {
    if (std::fabs(mbps * 1000.0 - phy_rate_kbps(r)) < 1e-6) {
      *out = r;
      return true;
    }
  }
  return false;
}

}  // namespace sg::sim
