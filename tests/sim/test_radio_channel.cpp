// Radio channel: addressing, latency, loss (independent and bursty),
// duplication, reordering, cuts, overflow and determinism.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "sg/sim/radio_channel.hpp"

using namespace sg::sim;
using sg::Status;

namespace {

struct Rx {
  uint32_t seq;
  uint64_t at_us;
};

// Sends `count` numbered frames from module 0 to the coordinator, one every
// `spacing_us`, and collects what arrives (sequence number, arrival time).
std::vector<Rx> run_uplink(const RadioParams& p, uint64_t seed, uint32_t count, uint64_t spacing_us = 1000) {
  uint64_t now = 0;
  RadioChannel ch(1, p, seed, &now);
  std::vector<Rx> got;
  uint8_t buf[RadioChannel::kMaxFrame];
  size_t len = 0;
  auto drain = [&]() {
    ch.deliver_due();
    while (ch.coordinator().receive(buf, sizeof buf, &len) == Status::ok) {
      uint32_t seq;
      std::memcpy(&seq, buf, 4);
      got.push_back(Rx{seq, now});
    }
  };
  for (uint32_t i = 0; i < count; ++i) {
    uint8_t f[8] = {};
    std::memcpy(f, &i, 4);
    REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
    for (uint64_t t = 0; t < spacing_us; t += 100) {
      now += 100;
      drain();
    }
  }
  for (int i = 0; i < 5000; ++i) {
    now += 100;
    drain();
  }
  return got;
}

}  // namespace

TEST_CASE("coordinator frames reach every module, module frames only the coordinator") {
  uint64_t now = 0;
  RadioParams p;
  p.ideal = true;
  RadioChannel ch(3, p, 1, &now);
  const uint8_t f[3] = {1, 2, 3};
  REQUIRE(ch.coordinator().send(f, 3) == Status::ok);
  uint8_t buf[250];
  size_t len = 0;
  for (size_t m = 0; m < 3; ++m) {
    REQUIRE(ch.module(m).receive(buf, sizeof buf, &len) == Status::ok);
    CHECK(len == 3);
    CHECK(ch.module(m).receive(buf, sizeof buf, &len) == Status::not_found);
  }
  REQUIRE(ch.module(1).send(f, 3) == Status::ok);
  CHECK(ch.coordinator().receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(ch.module(0).receive(buf, sizeof buf, &len) == Status::not_found);
  CHECK(ch.module(2).receive(buf, sizeof buf, &len) == Status::not_found);
  // Oversize frames are refused, short buffers drop the frame.
  static uint8_t big[251];
  CHECK(ch.coordinator().send(big, sizeof big) == Status::bad_length);
  REQUIRE(ch.module(0).send(f, 3) == Status::ok);
  CHECK(ch.coordinator().receive(buf, 2, &len) == Status::buffer_too_small);
  CHECK(ch.coordinator().receive(buf, sizeof buf, &len) == Status::not_found);
}

TEST_CASE("latency and jitter bound the arrival times") {
  RadioParams p;
  p.loss = 0;
  p.latency_us = 3000;
  p.jitter_us = 1000;
  const auto got = run_uplink(p, 5, 500, 10000);
  REQUIRE(got.size() == 500);
  double sum = 0;
  for (const Rx& r : got) {
    const double lat = static_cast<double>(r.at_us) - 10000.0 * r.seq;
    CHECK(lat >= 2000 - 1);
    CHECK(lat <= 4000 + 100);  // +100: the test delivers on a 100 us grid
    sum += lat;
  }
  CHECK(sum / got.size() == doctest::Approx(3050).epsilon(0.05));
}

TEST_CASE("independent loss matches its probability") {
  RadioParams p;
  p.loss = 0.1;
  p.jitter_us = 0;
  const auto got = run_uplink(p, 9, 20000);
  const double loss = 1.0 - static_cast<double>(got.size()) / 20000.0;
  CHECK(loss == doctest::Approx(0.1).epsilon(0.1));
}

TEST_CASE("Gilbert-Elliott loss has the mean loss and the mean burst length asked for") {
  RadioParams p;
  p.loss = 0.1;
  p.burst_len = 5;
  p.jitter_us = 0;
  const uint32_t n = 50000;
  const auto got = run_uplink(p, 11, n);
  std::vector<bool> seen(n, false);
  for (const Rx& r : got) seen[r.seq] = true;
  uint32_t lost = 0, bursts = 0;
  for (uint32_t i = 0; i < n; ++i) {
    if (!seen[i]) {
      ++lost;
      if (i == 0 || seen[i - 1]) ++bursts;
    }
  }
  CHECK(static_cast<double>(lost) / n == doctest::Approx(0.1).epsilon(0.15));
  CHECK(static_cast<double>(lost) / bursts == doctest::Approx(5.0).epsilon(0.15));
}

TEST_CASE("duplication and reordering: extra copies, overtaken frames, nothing lost") {
  RadioParams p;
  p.loss = 0;
  p.jitter_us = 0;
  p.duplicate = 0.2;
  p.reorder = 0.2;
  const uint32_t n = 5000;
  const auto got = run_uplink(p, 13, n);
  std::vector<int> copies(n, 0);
  int inversions = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    ++copies[got[i].seq];
    if (i > 0 && got[i].seq < got[i - 1].seq) ++inversions;
  }
  int dups = 0;
  for (int c : copies) {
    CHECK(c >= 1);
    dups += c - 1;
  }
  CHECK(static_cast<double>(dups) / n == doctest::Approx(0.2).epsilon(0.15));
  CHECK(inversions > static_cast<int>(n) / 20);
}

TEST_CASE("a cut link drops both ways, restoring it brings frames back") {
  uint64_t now = 0;
  RadioParams p;
  p.ideal = true;
  RadioChannel ch(2, p, 1, &now);
  ch.set_cut(1, true);
  const uint8_t f[1] = {7};
  uint8_t buf[250];
  size_t len;
  REQUIRE(ch.coordinator().send(f, 1) == Status::ok);
  CHECK(ch.module(0).receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(ch.module(1).receive(buf, sizeof buf, &len) == Status::not_found);
  REQUIRE(ch.module(1).send(f, 1) == Status::ok);
  CHECK(ch.coordinator().receive(buf, sizeof buf, &len) == Status::not_found);
  ch.set_cut(1, false);
  REQUIRE(ch.module(1).send(f, 1) == Status::ok);
  CHECK(ch.coordinator().receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(ch.stats().cut == 2);
}

TEST_CASE("inbox overflow drops new frames and counts them") {
  uint64_t now = 0;
  RadioParams p;
  p.ideal = true;
  p.inbox_frames = 4;
  RadioChannel ch(1, p, 1, &now);
  const uint8_t f[1] = {1};
  for (int i = 0; i < 6; ++i) REQUIRE(ch.module(0).send(f, 1) == Status::ok);
  CHECK(ch.stats().overflow == 2);
  CHECK(ch.stats().delivered == 4);
}

TEST_CASE("same seed, same channel behaviour; another seed, another one") {
  RadioParams p;
  p.loss = 0.2;
  p.burst_len = 3;
  p.duplicate = 0.05;
  p.reorder = 0.05;
  const auto a = run_uplink(p, 21, 2000), b = run_uplink(p, 21, 2000), c = run_uplink(p, 22, 2000);
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].seq == b[i].seq);
    CHECK(a[i].at_us == b[i].at_us);
  }
  bool differ = a.size() != c.size();
  for (size_t i = 0; !differ && i < a.size(); ++i) differ = a[i].seq != c[i].seq || a[i].at_us != c[i].at_us;
  CHECK(differ);
}

TEST_CASE("each direction has its own parameters and its own cut") {
  uint64_t now = 0;
  RadioParams clean;
  clean.loss = 0;
  clean.latency_us = 0;
  clean.jitter_us = 0;
  RadioChannel ch(2, clean, 1, &now);
  RadioParams deaf_up = clean;
  deaf_up.loss = 1.0;
  ch.set_params(Direction::up, deaf_up);
  CHECK(ch.params(Direction::down).loss == 0.0);
  CHECK(ch.params(Direction::up).loss == 1.0);
  const uint8_t f[1] = {5};
  uint8_t buf[250];
  size_t len = 0;
  REQUIRE(ch.coordinator().send(f, 1) == Status::ok);
  REQUIRE(ch.module(0).send(f, 1) == Status::ok);
  ch.deliver_due();
  CHECK(ch.module(0).receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(ch.module(1).receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(ch.coordinator().receive(buf, sizeof buf, &len) == Status::not_found);
  CHECK(ch.stats().lost == 1);

  ch.set_params(clean);
  ch.set_cut(1, Direction::down, true);  // module 1 no longer hears, but is still heard
  CHECK(ch.cut(1));
  REQUIRE(ch.coordinator().send(f, 1) == Status::ok);
  REQUIRE(ch.module(1).send(f, 1) == Status::ok);
  ch.deliver_due();
  CHECK(ch.module(0).receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(ch.module(1).receive(buf, sizeof buf, &len) == Status::not_found);
  CHECK(ch.coordinator().receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(ch.stats().cut == 1);
}

namespace {
struct Seen final : RadioObserver {
  std::vector<uint32_t> sent_by, taken_by;
  void on_send(uint32_t endpoint, const uint8_t*, size_t) override { sent_by.push_back(endpoint); }
  void on_take(uint32_t endpoint, const RadioFrame&) override { taken_by.push_back(endpoint); }
};
}  // namespace

TEST_CASE("test hooks: silence, filter, inject and observer") {
  uint64_t now = 0;
  RadioParams p;
  p.ideal = true;
  RadioChannel ch(2, p, 1, &now);
  Seen seen;
  ch.observer = &seen;
  const uint8_t keep[2] = {1, 0}, drop[2] = {2, 0};
  uint8_t buf[250];
  size_t len = 0;

  // A silenced module neither sends nor hears; nothing it tried is counted as sent.
  ch.set_silent(2, true);
  REQUIRE(ch.module(1).send(keep, 2) == Status::ok);
  REQUIRE(ch.coordinator().send(keep, 2) == Status::ok);
  CHECK(ch.coordinator().receive(buf, sizeof buf, &len) == Status::not_found);
  CHECK(ch.module(1).receive(buf, sizeof buf, &len) == Status::not_found);
  CHECK(ch.module(0).receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(ch.stats().sent == 1);
  CHECK(ch.stats().silenced == 2);
  ch.set_silent(2, false);

  // The filter drops chosen frames on delivery; an injected frame passes it.
  ch.filter = [](uint32_t dst, const RadioFrame& f) { return dst == 0 && f.data[0] == 2; };
  REQUIRE(ch.module(0).send(drop, 2) == Status::ok);
  REQUIRE(ch.module(0).send(keep, 2) == Status::ok);
  ch.inject(0, drop, 2);
  CHECK(ch.stats().filtered == 1);
  CHECK(ch.inbox_size(0) == 2);
  REQUIRE(ch.coordinator().receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(buf[0] == 1);
  REQUIRE(ch.coordinator().receive(buf, sizeof buf, &len) == Status::ok);
  CHECK(buf[0] == 2);

  CHECK(seen.sent_by == std::vector<uint32_t>{0, 1, 1});
  CHECK(seen.taken_by == std::vector<uint32_t>{1, 0, 0});
  ch.clear_inbox(0);
  CHECK(ch.inbox_size(0) == 0);
}

TEST_CASE("fixed capacity: frames beyond the in-flight queue are dropped and counted, later frames still flow") {
  uint64_t now = 0;
  RadioParams p;
  p.loss = 0;
  p.latency_us = 1000000;
  p.jitter_us = 0;
  p.inbox_frames = 1000;
  RadioChannel ch(1, p, 1, &now);  // 2 links: 2 * kInFlightPerLink deliveries at once
  const size_t cap = 2 * RadioChannel::kInFlightPerLink;
  const uint8_t f[1] = {3};
  for (size_t i = 0; i < cap + 44; ++i) REQUIRE(ch.module(0).send(f, 1) == Status::ok);
  CHECK(ch.stats().overflow == 44);
  now += 1000000;
  ch.deliver_due();
  CHECK(ch.inbox_size(0) == cap);
  REQUIRE(ch.module(0).send(f, 1) == Status::ok);  // room again once delivered
  CHECK(ch.stats().overflow == 44);
}

TEST_CASE("a held frame with no successor is released after its direction's hold timeout") {
  uint64_t now = 0;
  RadioParams p;
  p.loss = 0;
  p.latency_us = 0;
  p.jitter_us = 0;
  p.reorder = 1.0;  // every frame is held
  p.hold_timeout_us = 30000;
  RadioChannel ch(1, p, 1, &now);
  const uint8_t f[1] = {4};
  REQUIRE(ch.module(0).send(f, 1) == Status::ok);
  now += 29999;
  ch.deliver_due();
  CHECK(ch.inbox_size(0) == 0);
  CHECK(ch.next_due_us() == 30000);
  now += 1;
  ch.deliver_due();
  CHECK(ch.inbox_size(0) == 1);
}

TEST_CASE("with module_broadcast a module's frame reaches the coordinator and every other module") {
  uint64_t now = 0;
  RadioParams p;
  p.loss = 0;
  p.latency_us = 100;
  p.jitter_us = 0;
  p.module_broadcast = true;
  RadioChannel ch(4, p, 1, &now);
  const uint8_t f[3] = {9, 8, 7};
  REQUIRE(ch.module(1).send(f, sizeof f) == Status::ok);
  now = 100;
  ch.deliver_due();
  CHECK(ch.inbox_size(0) == 1);
  CHECK(ch.inbox_size(1) == 1);
  CHECK(ch.inbox_size(2) == 0);  // not back to the sender
  CHECK(ch.inbox_size(3) == 1);
  CHECK(ch.inbox_size(4) == 1);
  // A receiver's cut downlink keeps its peers' frames out; a sender's cut uplink keeps them in.
  ch.set_cut(3, Direction::down, true);
  REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
  ch.set_cut(2, Direction::up, true);
  REQUIRE(ch.module(2).send(f, sizeof f) == Status::ok);
  now = 200;
  ch.deliver_due();
  CHECK(ch.inbox_size(2) == 1);  // module 1 heard module 0, not module 2
  CHECK(ch.inbox_size(3) == 2);  // module 2 heard module 0 (and module 1 before)
  CHECK(ch.inbox_size(4) == 1);  // module 3's downlink is cut
  CHECK(ch.inbox_size(0) == 2);  // the coordinator heard module 0 only
  // A stalled coordinator does not silence the modules among themselves.
  ch.set_cut(2, Direction::up, false);
  ch.set_coordinator_cut(true);
  REQUIRE(ch.module(2).send(f, sizeof f) == Status::ok);
  now = 300;
  ch.deliver_due();
  CHECK(ch.inbox_size(0) == 2);
  CHECK(ch.inbox_size(1) == 2);
  CHECK(ch.inbox_size(2) == 2);
}

TEST_CASE("without module_broadcast module frames go to the coordinator only") {
  uint64_t now = 0;
  RadioParams p;
  p.ideal = true;
  RadioChannel ch(3, p, 1, &now);
  const uint8_t f[3] = {1, 2, 3};
  REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
  CHECK(ch.inbox_size(0) == 1);
  CHECK(ch.inbox_size(2) == 0);
  CHECK(ch.inbox_size(3) == 0);
}
