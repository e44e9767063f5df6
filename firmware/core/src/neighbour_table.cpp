// Neighbours' phases, clock offsets and extrapolation (see neighbour_table.hpp).
#include "sg/neighbour_table.hpp"

namespace sg {

void NeighbourTable::clear() {
  for (Entry& e : e_) e = Entry{};
}

void NeighbourTable::note(size_t m, const proto::RadioPhase& p, uint64_t rx_us) {
  if (m >= kMaxModules) return;
  Entry& e = e_[m];
  const uint32_t d = static_cast<uint32_t>(rx_us) - p.local_us;
  if (!e.heard) {
    e.offset_us = d;
  } else {
    const int32_t gap = static_cast<int32_t>(d - e.offset_us);
    if (gap < 0) {
      e.offset_us = d;  // a faster delivery: closer to the true offset
    } else {
      e.offset_us += static_cast<uint32_t>(gap / 16);  // follows drift upwards, slowly
    }
  }
  e.heard = true;
  e.last = p;
  e.rx_us = rx_us;
}

bool NeighbourTable::fresh(size_t m, uint64_t now_us, uint64_t stale_us) const {
  if (!heard(m)) return false;
  const Entry& e = e_[m];
  return now_us >= e.rx_us ? now_us - e.rx_us <= stale_us : true;
}

uint16_t NeighbourTable::angle_at(size_t m, size_t side, uint64_t now_us, uint64_t max_age_us) const {
  if (m >= kMaxModules) return 0;
  const Entry& e = e_[m];
  const uint16_t angle = side == 0 ? e.last.angle_left : e.last.angle_right;
  const int32_t omega = side == 0 ? e.last.omega_left : e.last.omega_right;
  const uint32_t sent_local = e.last.local_us + e.offset_us;  // the sample instant on our clock
  int64_t age = static_cast<int32_t>(static_cast<uint32_t>(now_us) - sent_local);
  if (age < 0) age = 0;
  if (age > static_cast<int64_t>(max_age_us)) age = static_cast<int64_t>(max_age_us);
  // omega * age in counts: |omega| <= 2^21 and age <= 2^32, so int64 holds it.
  const int64_t moved = static_cast<int64_t>(omega) * age / 1000000;
  return static_cast<uint16_t>(static_cast<uint32_t>(angle) + static_cast<uint32_t>(moved & 0xFFFF));
}

int32_t omega_cps(uint16_t before, uint16_t after, uint64_t dt_us) {
  if (dt_us == 0) return 0;
  const int16_t d = static_cast<int16_t>(static_cast<uint16_t>(after - before));  // the short way round
  int64_t w = static_cast<int64_t>(d) * 1000000 / static_cast<int64_t>(dt_us);
  const int64_t cap = proto::kMaxOmegaCps;
  if (w > cap) w = cap;
  if (w < -cap) w = -cap;
  return static_cast<int32_t>(w);
}

}  // namespace sg
