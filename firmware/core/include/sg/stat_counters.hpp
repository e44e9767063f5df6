// The device's event counters (the stats reply): one per entry of the
// schema's `stat` enum, counted by whichever part sees the event.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/hal.hpp"
#include "sg/proto/messages.hpp"

namespace sg {

/// The counters of the stats reply, one per entry of the schema's `stat` enum.
class StatCounters {
 public:
  void count(proto::Stat s, uint32_t n = 1) { v_[static_cast<size_t>(s)] += n; }
  uint32_t get(proto::Stat s) const {
    const size_t i = static_cast<size_t>(s);
    return i < kStatCount ? v_[i] : 0;
  }
  /// Fills a stats reply: the core's counters, then the radio driver's.
  void fill(proto::Stats* st, const RadioDriverStats& radio) const {
    st->counters.size = static_cast<uint16_t>(kStatCount);
    for (size_t i = 0; i < kStatCount; ++i) st->counters.data[i] = v_[i];
    put(st, proto::Stat::radio_rx_overflow, radio.rx_overflow);
    put(st, proto::Stat::radio_rx_oversize, radio.rx_oversize);
    put(st, proto::Stat::radio_tx_dropped, radio.tx_dropped);
    put(st, proto::Stat::radio_tx_failed, radio.tx_failed);
    put(st, proto::Stat::radio_tx_timeouts, radio.tx_timeouts);
    put(st, proto::Stat::radio_air_tx_us, radio.air_tx_us);
    put(st, proto::Stat::radio_air_collisions, radio.air_collisions);
    put(st, proto::Stat::radio_air_deferrals, radio.air_deferrals);
    put(st, proto::Stat::radio_air_queue_max_us, radio.air_queue_max_us);
    put(st, proto::Stat::radio_air_queue_mean_us, radio.air_queue_mean_us);
    put(st, proto::Stat::radio_air_busy_ppm, radio.air_busy_ppm);
  }
  /// Sets one entry of a filled reply (a value the core does not count itself).
  static void put(proto::Stats* st, proto::Stat s, uint32_t v) { st->counters.data[static_cast<size_t>(s)] = v; }

 private:
  uint32_t v_[kStatCount] = {};
};

}  // namespace sg
