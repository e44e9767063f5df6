// The device's event counters (the stats reply): one per entry of the
// schema's `stat` enum, counted by whichever part sees the event.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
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
  /// Fills a stats reply.
  void fill(proto::Stats* st) const {
    st->counters.size = static_cast<uint16_t>(kStatCount);
    for (size_t i = 0; i < kStatCount; ++i) st->counters.data[i] = v_[i];
  }

 private:
  uint32_t v_[kStatCount] = {};
};

}  // namespace sg
