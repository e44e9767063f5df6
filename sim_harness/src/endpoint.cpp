#include "sg/sim/endpoint.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "sg/serial_frame.hpp"

namespace sg::sim {

Endpoint::~Endpoint() {
  link_.detach();
  if (client_ >= 0) close(client_);
  if (waiting_ >= 0) close(waiting_);
  if (listen_ >= 0) close(listen_);
  if (slave_ >= 0) close(slave_);
  if (master_ >= 0) close(master_);
}

void Endpoint::open_stdio() { link_.attach(STDIN_FILENO, STDOUT_FILENO); }

bool Endpoint::open_pty(std::string* name) {
  master_ = posix_openpt(O_RDWR | O_NOCTTY);
  if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) return false;
  const char* path = ptsname(master_);
  if (path == nullptr) return false;
  slave_ = open(path, O_RDWR | O_NOCTTY);
  if (slave_ < 0) return false;
  termios t{};
  if (tcgetattr(slave_, &t) == 0) {
    cfmakeraw(&t);  // bytes pass unchanged: no echo, no line editing, no CR/LF translation
    (void)tcsetattr(slave_, TCSANOW, &t);
  }
  *name = path;
  link_.attach(master_, master_);
  return true;
}

bool Endpoint::open_tcp(const std::string& addr, int port, std::string* bound, std::string* error) {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<uint16_t>(port));
  if (inet_pton(AF_INET, addr.c_str(), &sa.sin_addr) != 1) {
    *error = "--bind: '" + addr + "' is not an IPv4 address";
    return false;
  }
  listen_ = socket(AF_INET, SOCK_STREAM, 0);
  if (listen_ < 0) {
    *error = std::string("cannot create a socket: ") + std::strerror(errno);
    return false;
  }
  const int one = 1;
  (void)setsockopt(listen_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  // A backlog, so that clients of a connect storm are accepted and told
  // they are refused instead of timing out in the kernel's queue.
  if (bind(listen_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0 || listen(listen_, 16) != 0) {
    *error = "cannot listen on " + addr + ":" + std::to_string(port) + ": " + std::strerror(errno);
    return false;
  }
  (void)fcntl(listen_, F_SETFL, fcntl(listen_, F_GETFL) | O_NONBLOCK);
  socklen_t len = sizeof sa;
  if (getsockname(listen_, reinterpret_cast<sockaddr*>(&sa), &len) != 0) {
    *error = std::string("getsockname: ") + std::strerror(errno);
    return false;
  }
  char text[INET_ADDRSTRLEN] = {};
  (void)inet_ntop(AF_INET, &sa.sin_addr, text, sizeof text);
  *bound = std::string(text) + ":" + std::to_string(ntohs(sa.sin_port));
  return true;
}

void Endpoint::refuse(int fd) {
  proto::Log lg;
  lg.level = proto::LogLevel::error;
  const size_t n = std::strlen(kBusyText) < sizeof lg.text.data ? std::strlen(kBusyText) : sizeof lg.text.data;
  std::memcpy(lg.text.data, kBusyText, n);
  lg.text.size = static_cast<uint8_t>(n);
  uint8_t frame[serial_frame_capacity(proto::Log::kMaxSize)];
  size_t len = 0;
  if (serial_encode_msg(lg, 0, frame, sizeof frame, &len) == Status::ok) {
    // Small enough for any socket buffer: a non-blocking send is all it needs.
    (void)send(fd, frame, len, MSG_DONTWAIT | MSG_NOSIGNAL);
  }
  (void)shutdown(fd, SHUT_RDWR);
  close(fd);
  ++refused_;
  std::fprintf(stderr, "syncgraph-emu: refused a client: another one is being served\n");
}

static uint64_t monotonic_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

void Endpoint::serve(int c) {
  // A large kernel send buffer is where a client that does not read hides
  // megabytes from the link's accounting; a small one still fills loopback fast.
  const int sndbuf = 64 << 10;
  (void)setsockopt(c, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
  client_ = c;
  link_.attach(c, c);
  std::fprintf(stderr, "syncgraph-emu: client connected\n");
}

void Endpoint::accept_waiting(int timeout_ms) {
  pollfd p{listen_, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) <= 0) return;
  for (;;) {
    const int c = accept(listen_, nullptr, nullptr);
    if (c < 0) return;  // EAGAIN: nobody else waiting
    if (client_ < 0) {
      serve(c);
    } else if (waiting_ < 0) {
      waiting_ = c;
      waiting_since_us_ = monotonic_now_us();
    } else {
      refuse(c);
    }
  }
}

void Endpoint::settle_waiting() {
  if (waiting_ < 0) return;
  if (client_ < 0) {
    serve(waiting_);
    waiting_ = -1;
  } else if (monotonic_now_us() - waiting_since_us_ > kWaitingGraceUs) {
    refuse(waiting_);
    waiting_ = -1;
  }
}

void Endpoint::service(int timeout_ms) {
  if (listen_ < 0) {
    link_.pump(timeout_ms);
    return;
  }
  settle_waiting();
  if (client_ < 0) {
    accept_waiting(timeout_ms);
    return;
  }
  // Wakes for a newcomer too, and never sleeps past the end of its grace.
  link_.pump(waiting_ >= 0 ? std::min(timeout_ms, 50) : timeout_ms, listen_);
  accept_waiting(0);
  settle_waiting();
}

void Endpoint::drop_client() {
  if (master_ >= 0) {
    // A pty outlives its readers: what the one that stopped reading left
    // behind is discarded, and the next program that opens it starts clean.
    link_.detach();
    (void)tcflush(slave_, TCIOFLUSH);
    link_.attach(master_, master_);
    std::fprintf(stderr, "syncgraph-emu: pty reader stopped reading; its pending output was discarded\n");
    return;
  }
  if (client_ < 0) return;
  if (!link_.output_failed()) link_.drain_output(200);  // the last replies of a host that stopped sending
  link_.detach();
  close(client_);
  client_ = -1;
  std::fprintf(stderr, "syncgraph-emu: client disconnected\n");
}

}  // namespace sg::sim
