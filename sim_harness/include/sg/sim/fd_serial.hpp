// sg::SerialLink over a file descriptor pair (stdin/stdout, a pty master or a
// TCP socket), for the emulator's serial port.
//
// Input is handed to the coordinator one frame at a time (up to and including
// a 0x00 delimiter) and only while the gate is open: the world closes the gate
// while a lockstep sim_step runs, so a request that arrives during a step is
// always handled after the step, never at a tick that depends on wall-clock
// timing. That is what makes lockstep deterministic.
//
// No client can stall the link (sim_harness/SERIAL_IO.md states the policy):
// - Framing is linear: each byte is searched for a delimiter once.
// - Input is bounded: at most kInputCapacity bytes are taken from the fd; the
//   rest waits in the kernel, which makes a flooding peer's writes block. A
//   run without a delimiter longer than the largest frame cannot be a frame:
//   its bytes are dropped up to the next delimiter and counted.
// - Output never blocks the caller. Telemetry is dropped (and counted) while
//   more than kTelemetryDropAbove bytes wait; every other frame (replies,
//   logs, learner events) is always queued. A peer that lets more than
//   kMaxUnreadOutput bytes pile up is not reading its replies: it is treated
//   as gone. A peer whose input has ended and whose output accepts nothing
//   for kHalfClosedStallUs is gone too, and so (when an unread timeout is
//   set, as lockstep does) is one that takes no output for that long while
//   its queue is congested.
#pragma once

#include <cstdint>
#include <vector>

#include "sg/hal.hpp"
#include "sg/serial_frame.hpp"
#include "sg/sim/rng.hpp"

namespace sg::sim {

class FdSerialLink final : public SerialLink {
 public:
  /// Largest run of input bytes without a delimiter that may still be a frame.
  static constexpr size_t kMaxRun = kMaxSerialFrame;
  /// Input taken from the fd before the link stops reading: room for a few
  /// queued requests while a lockstep step holds the gate closed.
  static constexpr size_t kInputCapacity = 16 * kMaxSerialFrame;
  /// Above this much unsent output telemetry is dropped instead of queued.
  static constexpr size_t kTelemetryDropAbove = 512u << 10;
  /// Output the lockstep scheduler waits on before stepping further (below
  /// the telemetry threshold, so a reading client never loses telemetry).
  static constexpr size_t kCongestedAbove = 128u << 10;
  /// Unsent output beyond this: the peer does not read its replies.
  static constexpr size_t kMaxUnreadOutput = 4u << 20;
  /// A half-closed peer that accepts no output for this long is gone.
  static constexpr uint64_t kHalfClosedStallUs = 500000;
  /// Unread timeout of a stdio/pty host in lockstep: the simulation waits for
  /// its reader, but not forever.
  static constexpr uint64_t kLockstepUnreadTimeoutUs = 2000000;
  /// Unread timeout of a TCP client (other clients wait for its slot).
  static constexpr uint64_t kTcpUnreadTimeoutUs = 500000;

  FdSerialLink();
  ~FdSerialLink() override;
  FdSerialLink(const FdSerialLink&) = delete;
  FdSerialLink& operator=(const FdSerialLink&) = delete;

  /// Attaches a peer; fds are switched to non-blocking and restored on detach.
  void attach(int in_fd, int out_fd);
  /// Forgets the peer (closing fds is the owner's job); buffered bytes are dropped.
  void detach();
  bool attached() const { return in_fd_ >= 0; }
  /// The peer can send nothing more (EOF, error, hang-up).
  bool input_ended() const { return in_closed_; }
  /// The peer cannot or will not take output: write error, unread output
  /// beyond kMaxUnreadOutput, or half-closed and not reading.
  bool output_failed() const { return out_closed_; }
  /// Either of the two: nothing useful can be exchanged both ways any more.
  bool peer_closed() const { return in_closed_ || out_closed_; }

  size_t read(uint8_t* buf, size_t cap) override;
  [[nodiscard]] Status write(const uint8_t* data, size_t len) override;

  /// Moves bytes between the fds and the buffers; waits up to timeout_ms
  /// (0 = do not wait) for input or output room. Never waits longer, and a
  /// signal ends the wait early, and so does input on wake_fd (if >= 0).
  void pump(int timeout_ms, int wake_fd = -1);
  /// Flushes output until it is empty, the peer is gone or timeout_ms passed.
  void drain_output(int timeout_ms);

  void set_gate(bool open) { gate_open_ = open; }
  /// True when a complete frame (a 0x00) is waiting in the input buffer.
  bool has_frame() const { return delim_at_ != kNone; }
  size_t pending_output() const { return out_.size() - out_pos_; }
  size_t pending_input() const { return in_.size() - in_pos_; }
  /// Lockstep should not step while this holds: the reader is behind.
  bool output_congested() const { return pending_output() > kCongestedAbove; }

  /// A peer that accepts no output for this long while output_congested()
  /// is gone (0 = never: realtime drops telemetry instead).
  void set_unread_timeout_us(uint64_t us) { unread_timeout_us_ = us; }

  /// Flips one bit in each of the next n bytes written (the corrupt_serial fault).
  void corrupt_next(uint32_t n, uint64_t seed);

  uint64_t dropped_bytes() const { return dropped_bytes_; }
  uint64_t dropped_telemetry() const { return dropped_telemetry_; }
  uint64_t overlong_runs() const { return overlong_runs_; }
  uint64_t discarded_input_bytes() const { return discarded_input_; }

 private:
  static constexpr size_t kNone = ~size_t{0};

  void read_available();
  void take_input(const uint8_t* data, size_t n);
  void flush_available();
  void compact_input();

  int in_fd_ = -1;
  int out_fd_ = -1;
  int in_flags_ = 0;
  int out_flags_ = 0;
  bool in_closed_ = false;   // EOF, error or hang-up reading
  bool out_closed_ = false;  // write error, unread output, or a stalled half-closed peer
  bool gate_open_ = true;

  std::vector<uint8_t> in_;  // reserved once at kInputCapacity; never grows past it
  size_t in_pos_ = 0;        // next byte to hand to the coordinator
  size_t delim_at_ = kNone;  // first 0x00 at or after in_pos_, if one is known
  size_t run_ = 0;           // bytes since the last delimiter (handed over or not)
  bool discarding_ = false;  // inside an over-long run: drop up to the next delimiter

  std::vector<uint8_t> out_;
  size_t out_pos_ = 0;
  uint64_t last_progress_us_ = 0;  // last time output was accepted (or became empty)
  uint64_t unread_timeout_us_ = 0;

  uint32_t corrupt_left_ = 0;
  Rng corrupt_rng_;
  uint64_t dropped_bytes_ = 0;
  uint64_t dropped_telemetry_ = 0;
  uint64_t overlong_runs_ = 0;
  uint64_t discarded_input_ = 0;
};

/// The message id of an encoded frame (optionally led by an idle 0x00), or
/// -1 if the frame is too short or its id byte is 0.
int frame_msg_id(const uint8_t* frame, size_t len);

}  // namespace sg::sim
