// The small hardware interfaces of one simulated device that need no model of
// their own: PWM comparators, the persistent store and the clock.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "sg/hal.hpp"

namespace sg::sim {

/// Comparator register pair of one module. A write takes effect at the next
/// timer-equals-zero (at most 100 us later on hardware); the world samples it
/// at its next physics step, which is the same thing at the step's resolution.
class SimPwm final : public PwmOutput {
 public:
  [[nodiscard]] Status set_comparator(Side side, uint16_t cmp) override;
  uint16_t comparator(Side side) const { return cmp_[side == Side::left ? 0 : 1]; }
  double duty(Side side) const;
  uint32_t rejected_writes() const { return rejected_; }
  /// Power-on state: both outputs LOW.
  void reset() { cmp_ = {0, 0}; }

 private:
  std::array<uint16_t, 2> cmp_{0, 0};
  uint32_t rejected_ = 0;
};

/// In-memory persistent store. Records are replaced whole (atomic by
/// construction); the object outlives reboots of the device that uses it.
class SimStore final : public Store {
 public:
  static constexpr size_t kMaxRecord = kMaxStoreRecordBytes;
  [[nodiscard]] Status load(StoreKey key, uint8_t* buf, size_t cap, size_t* len) override;
  [[nodiscard]] Status save(StoreKey key, const uint8_t* data, size_t len) override;
  /// Fault injection: the next save fails with store_error and changes nothing.
  void fail_next_save() { fail_next_ = true; }
  uint32_t saves() const { return saves_; }

 private:
  struct Record {
    bool present = false;
    std::vector<uint8_t> data;
  };
  std::array<Record, 16> records_{};
  bool fail_next_ = false;
  uint32_t saves_ = 0;
};

/// A device's view of the world clock: world time plus a signed offset. A
/// device powered on at world time b with a power-on offset o shows
/// now - b + o, so a rebooted device restarts near 0 as hardware does.
class SimClock final : public Clock {
 public:
  SimClock(const uint64_t* world_us, uint64_t boot_world_us, uint64_t power_on_us)
      : world_us_(world_us), offset_us_(static_cast<int64_t>(power_on_us) - static_cast<int64_t>(boot_world_us)) {}
  uint64_t now_us() const override { return static_cast<uint64_t>(static_cast<int64_t>(*world_us_) + offset_us_); }
  /// World time at which this clock shows device_us (0 if before power-on).
  uint64_t to_world_us(uint64_t device_us) const {
    const int64_t w = static_cast<int64_t>(device_us) - offset_us_;
    return w > 0 ? static_cast<uint64_t>(w) : 0;
  }

 private:
  const uint64_t* world_us_;
  int64_t offset_us_;
};

}  // namespace sg::sim
