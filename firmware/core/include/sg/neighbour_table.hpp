// What a device knows of the other modules' phases in distributed mode: the
// latest accepted phase report of every module, an estimate of each sender's
// clock offset, and the report's angles extrapolated to a local instant.
//
// A module reads it at its own tick instant (there is no global tick), the
// gateway at its telemetry tick. Extrapolation: angle + omega * age, where
// age = now - (sender's local_us + offset). The offset is the smallest
// receive-minus-send difference seen (the fastest delivery is the closest to
// the true offset: latency only adds), then followed upwards by 1/16 of each
// larger difference so that clock drift is tracked. Clocks are compared in
// their low 32 bits (wrap-safe for ages below half an hour). An age is never
// negative and never longer than the caller's stale time: a report older than
// that pulls on nobody.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/proto/messages.hpp"

namespace sg {

class NeighbourTable {
 public:
  /// Forgets every module (a new boot, or leaving distributed mode).
  void clear();
  /// Records module m's accepted report, received at local time rx_us.
  void note(size_t m, const proto::RadioPhase& p, uint64_t rx_us);
  bool heard(size_t m) const { return m < kMaxModules && e_[m].heard; }
  /// Heard within stale_us before now_us.
  bool fresh(size_t m, uint64_t now_us, uint64_t stale_us) const;
  /// Node 2m+side's angle at local time now_us, ANGLE_COUNTS; the age used
  /// is clamped to 0..max_age_us.
  uint16_t angle_at(size_t m, size_t side, uint64_t now_us, uint64_t max_age_us) const;
  /// The latest report of m (zeros if never heard).
  const proto::RadioPhase& last(size_t m) const { return e_[m < kMaxModules ? m : 0].last; }
  /// Local time its latest report arrived.
  uint64_t rx_us(size_t m) const { return m < kMaxModules ? e_[m].rx_us : 0; }
  /// Estimated offset: our clock minus the sender's, low 32 bits.
  uint32_t offset_us(size_t m) const { return m < kMaxModules ? e_[m].offset_us : 0; }

 private:
  struct Entry {
    bool heard = false;
    proto::RadioPhase last{};
    uint64_t rx_us = 0;
    uint32_t offset_us = 0;
  };
  Entry e_[kMaxModules];
};

/// Leg velocity from two samples dt_us apart, ANGLE_COUNTS per second, the
/// angle difference taken the short way round and clamped to MAX_OMEGA_CPS.
int32_t omega_cps(uint16_t before, uint16_t after, uint64_t dt_us);

}  // namespace sg
