// sg::SerialLink over a file descriptor pair (stdin/stdout, a pty master or a
// TCP socket), for the emulator's serial port.
//
// Output is buffered and flushed without blocking from the world's loop, so a
// host that is busy writing a request never deadlocks with an emulator that is
// busy writing telemetry. Input is handed to the coordinator one frame at a
// time (up to and including a 0x00 delimiter) and only while the gate is open:
// the world closes the gate while a lockstep sim_step runs, so a request that
// arrives during a step is always handled after the step, never at a tick that
// depends on wall-clock timing. That is what makes lockstep deterministic.
#pragma once

#include <cstdint>
#include <vector>

#include "sg/hal.hpp"
#include "sg/sim/rng.hpp"

namespace sg::sim {

class FdSerialLink final : public SerialLink {
 public:
  FdSerialLink() : corrupt_rng_(0, RngStream::misc, 1) {}
  ~FdSerialLink() override;
  FdSerialLink(const FdSerialLink&) = delete;
  FdSerialLink& operator=(const FdSerialLink&) = delete;

  /// Attaches a peer; fds are switched to non-blocking and restored on detach.
  void attach(int in_fd, int out_fd);
  /// Forgets the peer (closing fds is the owner's job); buffered bytes are dropped.
  void detach();
  bool attached() const { return in_fd_ >= 0; }
  /// True once the peer is gone: its input reached EOF or our output failed.
  bool peer_closed() const { return in_closed_ || out_closed_; }
  bool output_failed() const { return out_closed_; }

  size_t read(uint8_t* buf, size_t cap) override;
  [[nodiscard]] Status write(const uint8_t* data, size_t len) override;

  /// Moves bytes between the fds and the buffers; waits up to timeout_ms
  /// (0 = do not wait, -1 = until something happens) for input or output room.
  void pump(int timeout_ms);
  /// Blocks until the output buffer is empty or the peer is gone.
  void drain_output();

  void set_gate(bool open) { gate_open_ = open; }
  /// True when a complete frame (a 0x00) is waiting in the input buffer.
  bool has_frame() const;
  size_t pending_output() const { return out_.size() - out_pos_; }

  /// Flips one bit in each of the next n bytes written (the corrupt_serial fault).
  void corrupt_next(uint32_t n, uint64_t seed);
  /// Output beyond this many buffered bytes: wait for the reader (lockstep) or drop (realtime).
  void set_backpressure(bool block) { block_when_full_ = block; }
  uint64_t dropped_bytes() const { return dropped_; }

  static constexpr size_t kMaxBufferedOutput = 8u << 20;

 private:
  void read_available();
  void flush_available();

  int in_fd_ = -1;
  int out_fd_ = -1;
  int in_flags_ = 0;
  int out_flags_ = 0;
  bool in_closed_ = false;   // EOF or error reading
  bool out_closed_ = false;  // EPIPE or error writing
  bool gate_open_ = true;
  bool block_when_full_ = true;
  std::vector<uint8_t> in_;
  size_t in_pos_ = 0;
  std::vector<uint8_t> out_;
  size_t out_pos_ = 0;
  uint32_t corrupt_left_ = 0;
  Rng corrupt_rng_;
  uint64_t dropped_ = 0;
};

}  // namespace sg::sim
