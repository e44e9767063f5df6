#include "sg/sim/fd_serial.hpp"

#include <fcntl.h>
#include <poll.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "sg/proto/messages.hpp"

namespace sg::sim {
namespace {

uint64_t monotonic_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

// Bytes taken from the fd per read() in one pump: enough to keep a fast
// peer's throughput high, few enough that the world runs between bursts.
constexpr int kReadsPerPump = 256;

}  // namespace

int frame_msg_id(const uint8_t* frame, size_t len) {
  size_t i = 0;
  while (i < len && frame[i] == 0) ++i;  // the idle delimiter the core writes first
  // COBS: the first code byte says how many literal bytes follow before an
  // encoded zero. The body starts version, msg_id, so the id is literal only
  // when the code covers both; a code of 1 or 2 means one of them is 0.
  if (len - i < 3 || frame[i] < 3) return -1;
  return frame[i + 2];
}

FdSerialLink::FdSerialLink() : corrupt_rng_(0, RngStream::misc, 1) { in_.reserve(kInputCapacity); }

FdSerialLink::~FdSerialLink() { detach(); }

void FdSerialLink::attach(int in_fd, int out_fd) {
  detach();
  in_fd_ = in_fd;
  out_fd_ = out_fd;
  in_flags_ = fcntl(in_fd, F_GETFL);
  if (in_flags_ >= 0) (void)fcntl(in_fd, F_SETFL, in_flags_ | O_NONBLOCK);
  if (out_fd != in_fd) {
    out_flags_ = fcntl(out_fd, F_GETFL);
    if (out_flags_ >= 0) (void)fcntl(out_fd, F_SETFL, out_flags_ | O_NONBLOCK);
  }
  in_closed_ = out_closed_ = false;
  last_progress_us_ = monotonic_us();
}

void FdSerialLink::detach() {
  if (in_fd_ >= 0) {
    if (in_flags_ >= 0) (void)fcntl(in_fd_, F_SETFL, in_flags_);
    if (out_fd_ != in_fd_ && out_flags_ >= 0) (void)fcntl(out_fd_, F_SETFL, out_flags_);
  }
  in_fd_ = out_fd_ = -1;
  in_.clear();
  in_pos_ = 0;
  delim_at_ = kNone;
  run_ = 0;
  discarding_ = false;
  out_.clear();
  out_pos_ = 0;
}

size_t FdSerialLink::read(uint8_t* buf, size_t cap) {
  if (!gate_open_ || cap == 0) return 0;
  if (pending_input() == 0) read_available();
  const size_t avail = pending_input();
  if (avail == 0) return 0;
  // Hand over at most one frame: stop after the first delimiter.
  size_t n = delim_at_ != kNone ? delim_at_ - in_pos_ + 1 : avail;
  if (n > cap) n = cap;
  std::memcpy(buf, in_.data() + in_pos_, n);
  in_pos_ += n;
  if (delim_at_ != kNone && in_pos_ > delim_at_) {
    // The search for the next delimiter starts where the last one ended, so
    // no byte is searched twice by this path.
    const void* z = std::memchr(in_.data() + in_pos_, 0, in_.size() - in_pos_);
    delim_at_ = z != nullptr ? static_cast<size_t>(static_cast<const uint8_t*>(z) - in_.data()) : kNone;
  }
  if (in_pos_ == in_.size()) {
    in_.clear();
    in_pos_ = 0;
  }
  return n;
}

void FdSerialLink::take_input(const uint8_t* data, size_t n) {
  size_t i = 0;
  while (i < n) {
    const void* z = std::memchr(data + i, 0, n - i);
    const size_t k = z != nullptr ? static_cast<size_t>(static_cast<const uint8_t*>(z) - (data + i)) : n - i;
    if (discarding_) {
      discarded_input_ += k;
      i += k;
      if (z == nullptr) return;
      discarding_ = false;  // the delimiter is kept: it ends the cut frame for the decoder, which counts it
    } else if (run_ + k > kMaxRun) {
      // Too long to be a frame. Bytes of this run still waiting here are
      // dropped with the rest of it; those already handed over end in an
      // overflow the coordinator's decoder counts at the delimiter.
      const size_t tail = std::min(run_, pending_input());
      in_.resize(in_.size() - tail);
      discarded_input_ += tail;
      ++overlong_runs_;
      discarding_ = true;
      run_ = 0;
      continue;
    } else {
      in_.insert(in_.end(), data + i, data + i + k);
      run_ += k;
      i += k;
      if (z == nullptr) return;
    }
    if (delim_at_ == kNone) delim_at_ = in_.size();
    in_.push_back(0);
    run_ = 0;
    ++i;
  }
}

void FdSerialLink::compact_input() {
  if (in_pos_ == 0) return;
  in_.erase(in_.begin(), in_.begin() + static_cast<std::ptrdiff_t>(in_pos_));
  if (delim_at_ != kNone) delim_at_ -= in_pos_;
  in_pos_ = 0;
}

void FdSerialLink::read_available() {
  if (in_fd_ < 0 || in_closed_) return;
  uint8_t tmp[kInputCapacity];
  for (int reads = 0; reads < kReadsPerPump; ++reads) {
    if (kInputCapacity - in_.size() < kMaxSerialFrame) compact_input();
    const size_t room = kInputCapacity - in_.size();
    if (room == 0) return;  // full: the rest waits in the kernel until the coordinator reads
    const ssize_t n = ::read(in_fd_, tmp, room);
    if (n > 0) {
      take_input(tmp, static_cast<size_t>(n));
      if (static_cast<size_t>(n) < room) return;
      continue;
    }
    if (n == 0) {
      in_closed_ = true;
      return;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) in_closed_ = true;  // EIO: pty slave closed
    return;
  }
}

Status FdSerialLink::write(const uint8_t* data, size_t len) {
  if (in_fd_ < 0 || out_closed_) {
    dropped_bytes_ += len;
    return Status::io_error;  // nobody listening: the bytes are gone, say so
  }
  if (frame_msg_id(data, len) == proto::Telemetry::kId && pending_output() > kTelemetryDropAbove) {
    // The reader is far behind: a telemetry frame is the one kind a host can
    // miss (it sees the gap in the tick numbers), so it goes, not a reply.
    ++dropped_telemetry_;
    dropped_bytes_ += len;
    return Status::io_error;
  }
  if (pending_output() == 0) last_progress_us_ = monotonic_us();
  const size_t at = out_.size();
  out_.insert(out_.end(), data, data + len);
  for (size_t i = at; i < out_.size() && corrupt_left_ > 0; ++i, --corrupt_left_) {
    out_[i] ^= static_cast<uint8_t>(1u << corrupt_rng_.below(8));
  }
  if (pending_output() >= 4096) flush_available();
  if (pending_output() > kMaxUnreadOutput) {
    // Replies are never dropped one by one (a host would wait for them
    // forever); a peer this far behind is not reading and is let go.
    out_closed_ = true;
    return Status::io_error;
  }
  return Status::ok;
}

void FdSerialLink::corrupt_next(uint32_t n, uint64_t seed) {
  if (corrupt_left_ == 0) corrupt_rng_ = Rng(seed, RngStream::misc, 1);
  corrupt_left_ += n;
}

void FdSerialLink::flush_available() {
  while (out_fd_ >= 0 && !out_closed_ && out_pos_ < out_.size()) {
    const ssize_t n = ::write(out_fd_, out_.data() + out_pos_, out_.size() - out_pos_);
    if (n > 0) {
      out_pos_ += static_cast<size_t>(n);
      last_progress_us_ = monotonic_us();
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    out_closed_ = true;  // EPIPE and friends
  }
  if (out_pos_ == out_.size()) {
    out_.clear();
    out_pos_ = 0;
  } else if (out_pos_ > (1u << 20)) {
    out_.erase(out_.begin(), out_.begin() + static_cast<std::ptrdiff_t>(out_pos_));
    out_pos_ = 0;
  }
}

void FdSerialLink::pump(int timeout_ms, int wake_fd) {
  if (in_fd_ >= 0) flush_available();
  pollfd fds[3];
  nfds_t nfds = 0;
  int in_index = -1, out_index = -1;
  if (in_fd_ >= 0 && !in_closed_ && in_.size() - in_pos_ < kInputCapacity) {
    in_index = static_cast<int>(nfds);
    fds[nfds++] = pollfd{in_fd_, POLLIN, 0};
  }
  if (in_fd_ >= 0 && pending_output() > 0 && !out_closed_) {
    if (out_fd_ == in_fd_ && in_index >= 0) {
      fds[in_index].events |= POLLOUT;
      out_index = in_index;
    } else {
      out_index = static_cast<int>(nfds);
      fds[nfds++] = pollfd{out_fd_, POLLOUT, 0};
    }
  }
  if (wake_fd >= 0) fds[nfds++] = pollfd{wake_fd, POLLIN, 0};
  // With nothing to watch this is a plain sleep, so a caller's loop never spins.
  const int ready = ::poll(nfds > 0 ? fds : nullptr, nfds, timeout_ms);
  if (ready > 0) {
    if (in_index >= 0 && (fds[in_index].revents & (POLLIN | POLLHUP | POLLERR | POLLNVAL))) {
      read_available();  // collects the last bytes, then sees EOF
      if (fds[in_index].revents & (POLLERR | POLLNVAL)) in_closed_ = true;
    }
    if (out_index >= 0) {
      if (fds[out_index].revents & POLLOUT) flush_available();
      if (fds[out_index].revents & (POLLERR | POLLNVAL)) out_closed_ = true;
    }
  }
  // A peer that said it has nothing more to send but takes none of what it
  // asked for would hold the emulator forever.
  if (!out_closed_ && pending_output() > 0) {
    const uint64_t idle_us = monotonic_us() - last_progress_us_;
    if (in_closed_ && idle_us > kHalfClosedStallUs) out_closed_ = true;
    if (unread_timeout_us_ > 0 && output_congested() && idle_us > unread_timeout_us_) out_closed_ = true;
  }
}

void FdSerialLink::drain_output(int timeout_ms) {
  const uint64_t deadline = monotonic_us() + static_cast<uint64_t>(timeout_ms) * 1000u;
  while (!out_closed_ && out_fd_ >= 0 && pending_output() > 0) {
    flush_available();
    const uint64_t now = monotonic_us();
    if (pending_output() == 0 || now >= deadline) break;
    pollfd p{out_fd_, POLLOUT, 0};
    const int wait_ms = static_cast<int>(std::min<uint64_t>((deadline - now) / 1000u + 1, 100));
    if (::poll(&p, 1, wait_ms) < 0 && errno != EINTR) break;
    if (p.revents & (POLLERR | POLLNVAL | POLLHUP)) break;
  }
}

}  // namespace sg::sim
