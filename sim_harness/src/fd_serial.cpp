#include "sg/sim/fd_serial.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace sg::sim {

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
  in_.clear();
  in_pos_ = 0;
  out_.clear();
  out_pos_ = 0;
}

void FdSerialLink::detach() {
  if (in_fd_ < 0) return;
  if (in_flags_ >= 0) (void)fcntl(in_fd_, F_SETFL, in_flags_);
  if (out_fd_ != in_fd_ && out_flags_ >= 0) (void)fcntl(out_fd_, F_SETFL, out_flags_);
  in_fd_ = out_fd_ = -1;
  in_.clear();
  in_pos_ = 0;
  out_.clear();
  out_pos_ = 0;
}

bool FdSerialLink::has_frame() const {
  return std::memchr(in_.data() + in_pos_, 0, in_.size() - in_pos_) != nullptr;
}

size_t FdSerialLink::read(uint8_t* buf, size_t cap) {
  if (!gate_open_ || cap == 0) return 0;
  if (in_pos_ == in_.size()) read_available();
  const size_t avail = in_.size() - in_pos_;
  if (avail == 0) return 0;
  // Hand over at most one frame: stop after the first delimiter.
  const uint8_t* start = in_.data() + in_pos_;
  const void* zero = std::memchr(start, 0, avail);
  size_t n = zero ? static_cast<size_t>(static_cast<const uint8_t*>(zero) - start) + 1 : avail;
  if (n > cap) n = cap;
  std::memcpy(buf, start, n);
  in_pos_ += n;
  if (in_pos_ == in_.size()) {
    in_.clear();
    in_pos_ = 0;
  }
  return n;
}

Status FdSerialLink::write(const uint8_t* data, size_t len) {
  if (in_fd_ < 0 || out_closed_) {
    dropped_ += len;
    return Status::io_error;  // nobody listening: the bytes are gone, say so
  }
  if (pending_output() + len > kMaxBufferedOutput) {
    if (block_when_full_) {
      while (!out_closed_ && pending_output() + len > kMaxBufferedOutput) pump(100);
    }
    if (out_closed_ || pending_output() + len > kMaxBufferedOutput) {
      dropped_ += len;
      return Status::io_error;
    }
  }
  const size_t at = out_.size();
  out_.insert(out_.end(), data, data + len);
  for (size_t i = at; i < out_.size() && corrupt_left_ > 0; ++i, --corrupt_left_) {
    out_[i] ^= static_cast<uint8_t>(1u << corrupt_rng_.below(8));
  }
  if (pending_output() >= 4096) flush_available();
  return Status::ok;
}

void FdSerialLink::corrupt_next(uint32_t n, uint64_t seed) {
  if (corrupt_left_ == 0) corrupt_rng_ = Rng(seed, RngStream::misc, 1);
  corrupt_left_ += n;
}

void FdSerialLink::read_available() {
  if (in_fd_ < 0 || in_closed_) return;
  uint8_t tmp[4096];
  for (;;) {
    const ssize_t n = ::read(in_fd_, tmp, sizeof tmp);
    if (n > 0) {
      if (in_pos_ > 0 && in_pos_ == in_.size()) {
        in_.clear();
        in_pos_ = 0;
      }
      in_.insert(in_.end(), tmp, tmp + n);
      if (static_cast<size_t>(n) < sizeof tmp) return;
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

void FdSerialLink::flush_available() {
  while (out_fd_ >= 0 && !out_closed_ && out_pos_ < out_.size()) {
    const ssize_t n = ::write(out_fd_, out_.data() + out_pos_, out_.size() - out_pos_);
    if (n > 0) {
      out_pos_ += static_cast<size_t>(n);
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

void FdSerialLink::pump(int timeout_ms) {
  if (in_fd_ < 0 || peer_closed()) return;
  flush_available();
  pollfd fds[2];
  nfds_t nfds = 0;
  int in_index = -1, out_index = -1;
  if (!in_closed_) {
    in_index = static_cast<int>(nfds);
    fds[nfds++] = pollfd{in_fd_, POLLIN, 0};
  }
  if (pending_output() > 0 && !out_closed_) {
    if (out_fd_ == in_fd_ && in_index >= 0) {
      fds[in_index].events |= POLLOUT;
      out_index = in_index;
    } else {
      out_index = static_cast<int>(nfds);
      fds[nfds++] = pollfd{out_fd_, POLLOUT, 0};
    }
  }
  if (nfds == 0) return;
  if (::poll(fds, nfds, timeout_ms) <= 0) return;
  if (in_index >= 0 && (fds[in_index].revents & (POLLIN | POLLHUP | POLLERR | POLLNVAL))) {
    read_available();  // collects the last bytes, then sees EOF
    if (fds[in_index].revents & (POLLERR | POLLNVAL)) in_closed_ = true;
  }
  if (out_index >= 0) {
    if (fds[out_index].revents & POLLOUT) flush_available();
    if (fds[out_index].revents & (POLLERR | POLLNVAL)) out_closed_ = true;
  }
}

void FdSerialLink::drain_output() {
  while (!out_closed_ && out_fd_ >= 0 && pending_output() > 0) {
    flush_available();
    if (pending_output() == 0) break;
    pollfd p{out_fd_, POLLOUT, 0};
    if (::poll(&p, 1, 1000) <= 0 || (p.revents & (POLLERR | POLLNVAL | POLLHUP))) break;
  }
}

}  // namespace sg::sim
