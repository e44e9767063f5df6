// The emulator's fd serial link against a peer on a socketpair: frames handed
// over one at a time, bounded input, over-long runs dropped and counted,
// telemetry (only telemetry) dropped for a slow reader, a peer that does not
// read let go, half-close seen.
#include <doctest/doctest.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "sg/proto/messages.hpp"
#include "sg/serial_frame.hpp"
#include "sg/sim/fd_serial.hpp"

using namespace sg::sim;

namespace {

struct Pair {
  int ours = -1, peer = -1;
  Pair() {
    int fds[2];
    REQUIRE(socketpair(AF_UNIX, SOCK_STREAM, 0, fds) == 0);
    ours = fds[0];
    peer = fds[1];
  }
  ~Pair() {
    if (ours >= 0) close(ours);
    if (peer >= 0) close(peer);
  }
};

std::vector<uint8_t> frame(uint8_t id, size_t payload_len, uint16_t seq = 1) {
  std::vector<uint8_t> payload(payload_len, 0x5A);
  std::vector<uint8_t> out(sg::kMaxSerialFrame + 1);
  out[0] = 0;  // the idle delimiter the core writes first
  size_t len = 0;
  REQUIRE(sg::serial_encode(id, seq, payload.data(), payload.size(), out.data() + 1, out.size() - 1, &len) ==
          sg::Status::ok);
  out.resize(len + 1);
  return out;
}

// Everything the link hands over until it has nothing more, frame by frame.
std::vector<std::vector<uint8_t>> frames_read(FdSerialLink& link) {
  std::vector<std::vector<uint8_t>> got;
  std::vector<uint8_t> cur;
  uint8_t buf[64];
  for (int idle = 0; idle < 3;) {
    link.pump(20);
    const size_t n = link.read(buf, sizeof buf);
    if (n == 0) {
      ++idle;
      continue;
    }
    idle = 0;
    REQUIRE(std::count(buf, buf + n, 0) <= 1);  // never more than one delimiter per read
    cur.insert(cur.end(), buf, buf + n);
    if (buf[n - 1] == 0) {
      got.push_back(cur);
      cur.clear();
    }
  }
  return got;
}

}  // namespace

TEST_CASE("the message id is read from the encoded frame") {
  CHECK(frame_msg_id(frame(sg::proto::Telemetry::kId, 30).data(), 40) == sg::proto::Telemetry::kId);
  const auto ack = frame(sg::proto::Ack::kId, 0);
  CHECK(frame_msg_id(ack.data(), ack.size()) == sg::proto::Ack::kId);
  const uint8_t tiny[] = {0x00, 0x02};
  CHECK(frame_msg_id(tiny, sizeof tiny) == -1);
}

TEST_CASE("frames arriving together are handed over one at a time, intact") {
  Pair p;
  FdSerialLink link;
  link.attach(p.ours, p.ours);
  const auto a = frame(sg::proto::Ack::kId, 0, 1);
  const auto b = frame(sg::proto::Ack::kId, 0, 2);
  std::vector<uint8_t> both = a;
  both.insert(both.end(), b.begin(), b.end());
  REQUIRE(write(p.peer, both.data(), both.size()) == static_cast<ssize_t>(both.size()));
  const auto got = frames_read(link);
  // each frame is led by an idle 0x00, which comes out as an empty frame of its own
  REQUIRE(got.size() == 4);
  CHECK(got[1] == std::vector<uint8_t>(a.begin() + 1, a.end()));
  CHECK(got[3] == std::vector<uint8_t>(b.begin() + 1, b.end()));
  link.detach();
}

TEST_CASE("a run without a delimiter is dropped up to the next one, and what follows gets through") {
  Pair p;
  FdSerialLink link;
  link.attach(p.ours, p.ours);
  link.set_gate(false);  // nobody reads: the input must still stay bounded
  std::vector<uint8_t> junk(1u << 16, 0x41);
  const auto good = frame(sg::proto::Ack::kId, 0, 7);
  size_t sent = 0, peak = 0;
  while (sent < (4u << 20)) {  // 4 MB without a 0x00
    const ssize_t n = send(p.peer, junk.data(), junk.size(), MSG_DONTWAIT);
    if (n > 0) sent += static_cast<size_t>(n);
    link.pump(0);
    peak = std::max(peak, link.pending_input());
  }
  CHECK(peak <= FdSerialLink::kInputCapacity);
  link.set_gate(true);
  REQUIRE(write(p.peer, good.data(), good.size()) == static_cast<ssize_t>(good.size()));
  const auto got = frames_read(link);
  REQUIRE(!got.empty());
  CHECK(got.back() == std::vector<uint8_t>(good.begin() + 1, good.end()));
  CHECK(link.overlong_runs() == 1);
  CHECK(link.discarded_input_bytes() + FdSerialLink::kMaxRun >= sent);
  link.detach();
}

TEST_CASE("with the gate closed input stops at its capacity and the rest waits in the kernel") {
  Pair p;
  FdSerialLink link;
  link.attach(p.ours, p.ours);
  link.set_gate(false);
  const auto f = frame(sg::proto::Ack::kId, 0);
  size_t sent = 0;
  for (int i = 0; i < 5000; ++i) {
    const ssize_t n = send(p.peer, f.data(), f.size(), MSG_DONTWAIT);
    if (n <= 0) break;
    sent += static_cast<size_t>(n);
    link.pump(0);
  }
  CHECK(link.pending_input() <= FdSerialLink::kInputCapacity);
  CHECK(sent > FdSerialLink::kInputCapacity);  // more was offered than it took
  CHECK(link.has_frame());
  CHECK(link.overlong_runs() == 0);  // short frames are kept, never counted as junk
  link.detach();
}

TEST_CASE("for a peer that does not read, telemetry is dropped first and replies never") {
  Pair p;
  FdSerialLink link;
  link.attach(p.ours, p.ours);
  const auto tel = frame(sg::proto::Telemetry::kId, 600);
  const auto reply = frame(sg::proto::Ack::kId, 0);
  size_t tel_ok = 0;
  for (int i = 0; i < 20000; ++i) {
    if (link.write(tel.data(), tel.size()) == sg::Status::ok) ++tel_ok;
  }
  CHECK(link.dropped_telemetry() > 0);
  CHECK(tel_ok + link.dropped_telemetry() == 20000);
  CHECK(link.pending_output() <= FdSerialLink::kTelemetryDropAbove + tel.size());
  CHECK_FALSE(link.output_failed());
  // replies are queued beyond the telemetry threshold...
  const size_t before = link.pending_output();
  REQUIRE(link.write(reply.data(), reply.size()) == sg::Status::ok);
  CHECK(link.pending_output() == before + reply.size());
  // ...until so much is unread that the peer counts as gone
  int written = 0;
  while (!link.output_failed() && written < 2000000) {
    (void)link.write(reply.data(), reply.size());
    ++written;
  }
  CHECK(link.output_failed());
  CHECK(link.pending_output() <= FdSerialLink::kMaxUnreadOutput + reply.size());
  link.detach();
}

TEST_CASE("a half-closed peer is seen, and let go when it takes no output") {
  Pair p;
  FdSerialLink link;
  link.attach(p.ours, p.ours);
  const auto tel = frame(sg::proto::Telemetry::kId, 600);
  for (int i = 0; i < 2000; ++i) (void)link.write(tel.data(), tel.size());
  REQUIRE(link.pending_output() > 0);
  REQUIRE(shutdown(p.peer, SHUT_WR) == 0);
  for (int i = 0; i < 200 && !link.input_ended(); ++i) link.pump(10);
  CHECK(link.input_ended());
  CHECK_FALSE(link.output_failed());
  for (int i = 0; i < 200 && !link.output_failed(); ++i) link.pump(10);
  CHECK(link.output_failed());
  link.detach();
}

TEST_CASE("with an unread timeout, a connected peer that takes nothing while congested is let go") {
  Pair p;
  FdSerialLink link;
  link.attach(p.ours, p.ours);
  link.set_unread_timeout_us(100000);
  const auto reply = frame(sg::proto::Ack::kId, 0);
  while (!link.output_congested()) REQUIRE(link.write(reply.data(), reply.size()) == sg::Status::ok);
  for (int i = 0; i < 300 && !link.output_failed(); ++i) link.pump(10);
  CHECK(link.output_failed());
  CHECK_FALSE(link.input_ended());  // it never hung up: it just stopped reading
  link.detach();
}

TEST_CASE("without an unread timeout a congested but connected peer is kept") {
  Pair p;
  FdSerialLink link;
  link.attach(p.ours, p.ours);
  const auto reply = frame(sg::proto::Ack::kId, 0);
  while (!link.output_congested()) REQUIRE(link.write(reply.data(), reply.size()) == sg::Status::ok);
  for (int i = 0; i < 30; ++i) link.pump(10);
  CHECK_FALSE(link.output_failed());
  link.detach();
}

TEST_CASE("a closed peer makes writes fail instead of blocking") {
  signal(SIGPIPE, SIG_IGN);  // as the emulator does: EPIPE is an answer, not a death
  Pair p;
  FdSerialLink link;
  link.attach(p.ours, p.ours);
  close(p.peer);
  p.peer = -1;
  const auto reply = frame(sg::proto::Ack::kId, 0);
  for (int i = 0; i < 5000 && !link.output_failed(); ++i) {
    (void)link.write(reply.data(), reply.size());
    link.pump(0);
  }
  CHECK(link.output_failed());
  CHECK(link.write(reply.data(), reply.size()) == sg::Status::io_error);
  link.detach();
}
