// The only way hardware reaches the firmware core.
//
// firmware/esp32/ implements these with ESP-IDF drivers; sim_harness/
// implements them with simulated motors, encoders, radio and clock. The core
// holds references to these interfaces and never includes a platform header.
// Every call is non-blocking and returns a Status (never throws, never
// allocates); implementations must be callable from the control task only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/proto/status.hpp"  // generated: enum class Status

namespace sg {

/// Leg side within a module: node index = 2 * module + side.
enum class Side : uint8_t { left = 0, right = 1 };

/// Monotonic time since power-on.
class Clock {
 public:
  virtual ~Clock() = default;
  /// Microseconds since power-on; never decreases.
  virtual uint64_t now_us() const = 0;
};

/// One module's two PWM outputs (MCPWM comparators on hardware).
class PwmOutput {
 public:
  virtual ~PwmOutput() = default;
  /// Writes the comparator of one leg; takes effect at the next timer-equals-zero.
  /// cmp must be within 0..TOP; an implementation rejects anything else with
  /// Status::bad_field and leaves the output unchanged.
  [[nodiscard]] virtual Status set_comparator(Side side, uint16_t cmp) = 0;
};

/// One module's two leg encoders.
class EncoderInput {
 public:
  virtual ~EncoderInput() = default;
  /// Latest leg angle in radians, wrapped to [0, 2*pi). On failure returns a
  /// non-ok Status and leaves *angle_rad untouched.
  [[nodiscard]] virtual Status read_angle(Side side, float* angle_rad) = 0;
};

/// Broadcast datagram radio (ESP-NOW on hardware). Frames are opaque bytes
/// here; sealing and checking tags is the core's job.
/// What a radio driver counts below the core: frames lost before the core
/// could see them, sends that never reached the air. Reported in the stats
/// reply; a driver that counts nothing reports zeros.
struct RadioDriverStats {
  uint32_t rx_overflow = 0;  ///< received frames dropped: the receive ring was full
  uint32_t rx_oversize = 0;  ///< received frames dropped: longer than max_radio
  uint32_t tx_dropped = 0;   ///< frames not queued (ring full) or refused by the radio
  uint32_t tx_failed = 0;    ///< sends whose completion reported failure
  uint32_t tx_timeouts = 0;  ///< sends whose completion never came
  // What a driver that models the air counts (the emulator's airtime model;
  // hardware drivers leave them zero).
  uint32_t air_tx_us = 0;          ///< airtime of this device's frames, us (wraps)
  uint32_t air_collisions = 0;     ///< frames of this device lost in an overlap
  uint32_t air_deferrals = 0;      ///< frames held back: the medium was busy
  uint32_t air_queue_max_us = 0;   ///< longest wait of a frame for the medium
  uint32_t air_queue_mean_us = 0;  ///< mean wait of a frame for the medium
  uint32_t air_busy_ppm = 0;       ///< medium busy fraction, parts per million
};

class Radio {
 public:
  virtual ~Radio() = default;
  /// The driver's own counters (see RadioDriverStats).
  virtual RadioDriverStats driver_stats() const { return {}; }
  /// Queues one frame (at most max_radio bytes) for broadcast.
  [[nodiscard]] virtual Status send(const uint8_t* frame, size_t len) = 0;
  /// Copies the oldest received frame into buf and sets *len; returns
  /// Status::not_found when nothing is waiting, Status::buffer_too_small
  /// (frame dropped) when it does not fit.
  [[nodiscard]] virtual Status receive(uint8_t* buf, size_t cap, size_t* len) = 0;
};

/// Byte stream to the host (UART / USB serial on hardware).
class SerialLink {
 public:
  virtual ~SerialLink() = default;
  /// Reads up to cap bytes that have arrived; returns how many (0 if none).
  virtual size_t read(uint8_t* buf, size_t cap) = 0;
  /// Writes all len bytes or returns a non-ok Status (nothing partial is
  /// reported as success).
  [[nodiscard]] virtual Status write(const uint8_t* data, size_t len) = 0;
};

/// Keys of the persistent store. Each record is written atomically: after a
/// power cut at any point, load() returns either the old or the new value.
enum class StoreKey : uint8_t {
  identity = 1,     ///< device id, network id, network key
  boot_epoch = 2,   ///< this device's radio epoch
  peer_epoch = 3,   ///< highest coordinator epoch a module has accepted
  calibration = 4,  ///< per-leg comparator -> frequency curves
  estop = 5,        ///< latched emergency stop survives reboots
  module_epochs = 6,///< coordinator: highest radio epoch accepted from each module (replay floor after a reboot)
  neighbour_epochs = 7,///< module: highest radio epoch accepted from each other module (distributed mode)
};

/// Largest record the core ever stores (the calibration record is 2177 bytes);
/// every Store implementation must accept records up to this size.
inline constexpr size_t kMaxStoreRecordBytes = 4096;

/// Small persistent key-value store (NVS on hardware).
class Store {
 public:
  virtual ~Store() = default;
  /// Copies the record into buf. Status::not_found if absent,
  /// Status::store_error if corrupt, Status::buffer_too_small if cap is short.
  [[nodiscard]] virtual Status load(StoreKey key, uint8_t* buf, size_t cap, size_t* len) = 0;
  /// Replaces the record atomically.
  [[nodiscard]] virtual Status save(StoreKey key, const uint8_t* data, size_t len) = 0;
};

}  // namespace sg
