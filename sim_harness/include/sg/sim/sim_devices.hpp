// The small hardware interfaces of one simulated device that need no model of
// their own: PWM comparators, the persistent store, the clock and an
// in-memory serial link. They are the one set of stand-ins for hardware: the
// emulator, the core tests and the reliability checks all use them.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include "sg/hal.hpp"
#include "sg/proto/messages.hpp"

namespace sg::sim {

/// Comparator register pair of one module. A write takes effect at the next
/// timer-equals-zero (at most 100 us later on hardware); the world samples it
/// at its next physics step, which is the same thing at the step's resolution.
class SimPwm final : public PwmOutput {
 public:
  [[nodiscard]] Status set_comparator(Side side, uint16_t cmp) override;
  uint16_t comparator(Side side) const { return cmp_[side == Side::left ? 0 : 1]; }
  // Inline: the world reads it for every leg on every physics step.
  double duty(Side side) const { return static_cast<double>(comparator(side)) / static_cast<double>(proto::kTop); }
  /// Values above TOP the firmware tried to write (refused, as the driver refuses them).
  uint32_t rejected_writes() const { return rejected_; }
  /// Comparator values taken.
  uint64_t writes() const { return writes_; }
  /// Power-on state: both outputs LOW.
  void reset() { cmp_ = {0, 0}; }

 private:
  std::array<uint16_t, 2> cmp_{0, 0};
  uint32_t rejected_ = 0;
  uint64_t writes_ = 0;
};

/// Power loss during a save, planned across several stores: the save with
/// index `cut_at`, counted over every store that shares the plan, fails and
/// the device that made it is dead until it is powered on again.
struct PowerCutPlan {
  uint64_t saves = 0;            ///< saves counted so far
  uint64_t cut_at = UINT64_MAX;  ///< index of the save during which power fails
  bool torn = false;             ///< true: that record is left half written (a non-atomic store)
  int cut_device = kNoDevice;    ///< the device whose save was cut
  static constexpr int kNoDevice = -2;
};

/// In-memory persistent store. Records are replaced whole (atomic by
/// construction, unless a PowerCutPlan asks for a torn write); the object
/// outlives reboots of the device that uses it. Every buffer is reserved at
/// construction, so saves never allocate.
class SimStore final : public Store {
 public:
  static constexpr size_t kMaxRecord = kMaxStoreRecordBytes;
  SimStore();
  /// `device` is what the plan reports as cut_device when this store's save is cut.
  SimStore(PowerCutPlan* plan, int device);
  [[nodiscard]] Status load(StoreKey key, uint8_t* buf, size_t cap, size_t* len) override;
  [[nodiscard]] Status save(StoreKey key, const uint8_t* data, size_t len) override;
  /// Fault injection: the next save fails with store_error and changes nothing.
  void fail_next_save() { fail_next_ = true; }
  /// Fault injection: every save fails until this is cleared.
  void set_fail_saves(bool fail) { fail_all_ = fail; }
  /// A store without power refuses saves (set when a planned cut hits it).
  bool powered() const { return powered_; }
  void set_powered(bool p) { powered_ = p; }
  /// Removes a record, as a flash erase would.
  void erase(StoreKey key);
  uint32_t saves() const { return saves_; }

 private:
  struct Record {
    bool present = false;
    std::vector<uint8_t> data;
  };
  std::array<Record, 16> records_{};
  std::vector<uint8_t> staging_;  // the next value is built here, then swapped in
  PowerCutPlan* plan_ = nullptr;
  int device_ = 0;
  bool powered_ = true;
  bool fail_next_ = false;
  bool fail_all_ = false;
  uint32_t saves_ = 0;
};

/// A device's view of the world clock: world time plus a signed offset. A
/// device powered on at world time b with a power-on offset o shows
/// now - b + o, so a rebooted device restarts near 0 as hardware does.
class SimClock final : public Clock {
 public:
  /// Shows power_on_us at world time boot_world_us and then runs at
  /// (1 + drift_ppb * 1e-9) of world time (a crystal's error; 0: exact).
  SimClock(const uint64_t* world_us, uint64_t boot_world_us, uint64_t power_on_us, int32_t drift_ppb = 0)
      : world_us_(world_us),
        boot_world_us_(boot_world_us),
        power_on_us_(power_on_us),
        offset_us_(static_cast<int64_t>(power_on_us) - static_cast<int64_t>(boot_world_us)),
        drift_ppb_(drift_ppb) {}
  uint64_t now_us() const override {
    if (drift_ppb_ == 0 || *world_us_ < boot_world_us_) {
      return static_cast<uint64_t>(static_cast<int64_t>(*world_us_) + offset_us_);
    }
    return power_on_us_ + drifted(*world_us_ - boot_world_us_);
  }
  /// The earliest world time at which this clock shows device_us or more
  /// (0 if before power-on).
  uint64_t to_world_us(uint64_t device_us) const;
  int32_t drift_ppb() const { return drift_ppb_; }

 private:
  /// Device microseconds after `elapsed_us` world microseconds since boot
  /// (exact integers: elapsed is split at 1e9 so nothing overflows).
  uint64_t drifted(uint64_t elapsed_us) const {
    constexpr int64_t kBillion = 1000000000;
    const int64_t q = static_cast<int64_t>(elapsed_us / kBillion), r = static_cast<int64_t>(elapsed_us % kBillion);
    return static_cast<uint64_t>(static_cast<int64_t>(elapsed_us) + q * drift_ppb_ + r * drift_ppb_ / kBillion);
  }

  const uint64_t* world_us_;
  uint64_t boot_world_us_;
  uint64_t power_on_us_;
  int64_t offset_us_;
  int32_t drift_ppb_;
};

/// A serial link that is two byte queues in memory: what a test writes into
/// `in` the device reads; what the device writes lands in `out`.
class MemorySerial final : public SerialLink {
 public:
  std::deque<uint8_t> in;
  std::vector<uint8_t> out;
  size_t read(uint8_t* buf, size_t cap) override;
  [[nodiscard]] Status write(const uint8_t* data, size_t len) override;
};

}  // namespace sg::sim
