// The airtime model: frame airtime per PHY, carrier sense and backoff,
// collisions of overlapping senders, its counters, determinism, and the
// drifting device clocks.
#include <doctest/doctest.h>

#include <cstring>
#include <vector>

#include "sg/sim/radio_channel.hpp"
#include "sg/sim/sim_devices.hpp"

using namespace sg::sim;
using sg::Status;
using sg::proto::PhyRate;

namespace {

RadioParams clean() {
  RadioParams p;
  p.loss = 0;
  p.latency_us = 0;
  p.jitter_us = 0;
  return p;
}

AirParams air(PhyRate phy, uint32_t spread_us = 0) {
  AirParams a;
  a.enabled = true;
  a.phy = phy;
  a.send_spread_us = spread_us;
  return a;
}

struct Arrival {
  uint32_t tag;
  uint64_t at_us;
};

// Steps the channel 1 us at a time until `until_us`, collecting the
// coordinator's frames (first byte: a tag).
void run_to(RadioChannel& ch, uint64_t* now, uint64_t until_us, std::vector<Arrival>* got) {
  uint8_t buf[RadioChannel::kMaxFrame];
  size_t len = 0;
  while (*now < until_us) {
    ++*now;
    ch.deliver_due();
    while (ch.coordinator().receive(buf, sizeof buf, &len) == Status::ok) got->push_back(Arrival{buf[0], *now});
  }
}

}  // namespace

TEST_CASE("frame airtime: preamble, PLCP header, 43 bytes of MAC and ESP-NOW framing, payload at the rate") {
  CHECK(espnow_overhead_bytes() == 43);
  // DSSS long preamble: 192 us + 8 * (payload + 43) bits at the rate, rounded up.
  CHECK(frame_airtime_us(PhyRate::dsss_1m, 34) == 192 + 8 * 77);
  CHECK(frame_airtime_us(PhyRate::dsss_2m, 34) == 192 + 4 * 77);
  CHECK(frame_airtime_us(PhyRate::dsss_5m5, 34) == 192 + 112);  // 616 bits / 5.5 = 112
  CHECK(frame_airtime_us(PhyRate::dsss_11m, 250) == 192 + 214);  // 2344 bits / 11 = 213.1, rounded up
  // OFDM: 20 us + 4 us per symbol of (22 + bits) / (4 * rate) + 6 us extension.
  CHECK(frame_airtime_us(PhyRate::ofdm_6m, 34) == 20 + 4 * 27 + 6);   // 638 / 24 = 26.6
  CHECK(frame_airtime_us(PhyRate::ofdm_54m, 34) == 20 + 4 * 3 + 6);   // 638 / 216 = 2.95
  CHECK(frame_airtime_us(PhyRate::ofdm_54m, 250) == 20 + 4 * 11 + 6); // 2366 / 216 = 10.95
  const PhyTiming d = phy_timing(PhyRate::dsss_1m), o = phy_timing(PhyRate::ofdm_24m);
  CHECK(d.slot_us == 20);
  CHECK(d.difs_us == 50);
  CHECK(d.cw_min == 31);
  CHECK(o.slot_us == 9);
  CHECK(o.difs_us == 28);
  CHECK(o.cw_min == 15);
  PhyRate r{};
  CHECK(phy_rate_from_mbps(5.5, &r));
  CHECK(r == PhyRate::dsss_5m5);
  CHECK(phy_rate_from_mbps(54, &r));
  CHECK(r == PhyRate::ofdm_54m);
  CHECK_FALSE(phy_rate_from_mbps(3, &r));
  CHECK_FALSE(phy_rate_from_mbps(5, &r));
}

TEST_CASE("a lone sender on an idle medium goes at once and arrives when its airtime ends") {
  uint64_t now = 1000;
  RadioChannel ch(1, clean(), air(PhyRate::dsss_1m), 1, &now);
  const uint8_t f[34] = {7};
  REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
  std::vector<Arrival> got;
  run_to(ch, &now, 5000, &got);
  REQUIRE(got.size() == 1);
  CHECK(got[0].at_us == 1000 + 808);
  const sg::RadioDriverStats s = ch.driver_stats(1);
  CHECK(s.air_tx_us == 808);
  CHECK(s.air_deferrals == 0);
  CHECK(s.air_collisions == 0);
  CHECK(s.air_queue_max_us == 0);
  // 808 us busy out of the 4000 us since the channel was made.
  CHECK(ch.air()->busy_us() == 808);
  CHECK(ch.air()->busy_ppm(now) == 808u * 1000000u / 4000u);
}

TEST_CASE("two senders that start in the same slot collide and both frames are lost") {
  uint64_t now = 1000;
  RadioChannel ch(2, clean(), air(PhyRate::dsss_1m), 1, &now);
  const uint8_t a[34] = {1}, b[34] = {2};
  REQUIRE(ch.module(0).send(a, sizeof a) == Status::ok);
  REQUIRE(ch.module(1).send(b, sizeof b) == Status::ok);
  std::vector<Arrival> got;
  run_to(ch, &now, 5000, &got);
  CHECK(got.empty());
  CHECK(ch.stats().collided == 2);
  CHECK(ch.driver_stats(1).air_collisions == 1);
  CHECK(ch.driver_stats(2).air_collisions == 1);
  // Overlapping frames are counted once in the busy time.
  CHECK(ch.air()->busy_us() == 808);
}

TEST_CASE("a sender that finds the medium busy defers, backs off in slots and then gets through") {
  uint64_t now = 1000;
  RadioChannel ch(2, clean(), air(PhyRate::dsss_1m), 1, &now);
  const uint8_t a[34] = {1}, b[34] = {2};
  REQUIRE(ch.module(0).send(a, sizeof a) == Status::ok);
  std::vector<Arrival> got;
  run_to(ch, &now, 1100, &got);  // module 0 is on air
  REQUIRE(ch.module(1).send(b, sizeof b) == Status::ok);
  run_to(ch, &now, 10000, &got);
  REQUIRE(got.size() == 2);
  CHECK(got[0].tag == 1);
  CHECK(got[0].at_us == 1808);
  CHECK(got[1].tag == 2);
  // Its start: DIFS after the medium went idle plus 0..31 slots of 20 us.
  const uint64_t start = got[1].at_us - 808;
  CHECK(start >= 1808 + 50);
  CHECK(start <= 1808 + 50 + 31 * 20);
  CHECK((start - 1808 - 50) % 20 == 0);
  const sg::RadioDriverStats s = ch.driver_stats(2);
  CHECK(s.air_deferrals == 1);
  CHECK(s.air_queue_max_us == start - 1100);
  CHECK(s.air_collisions == 0);
}

TEST_CASE("a full transmit queue refuses the send and counts it as dropped") {
  uint64_t now = 0;
  AirParams a = air(PhyRate::dsss_1m);
  a.queue_frames = 3;
  RadioChannel ch(1, clean(), a, 1, &now);
  const uint8_t f[200] = {};
  for (int i = 0; i < 3; ++i) CHECK(ch.module(0).send(f, sizeof f) == Status::ok);
  CHECK(ch.module(0).send(f, sizeof f) == Status::busy);
  CHECK(ch.stats().refused == 1);
  CHECK(ch.driver_stats(1).tx_dropped == 1);
}

TEST_CASE("a silenced sender's queued frames never reach the air") {
  uint64_t now = 0;
  RadioChannel ch(1, clean(), air(PhyRate::dsss_1m), 1, &now);
  now = 1000;  // idle for longer than DIFS: the first frame goes at once
  const uint8_t f[100] = {};
  for (int i = 0; i < 4; ++i) REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
  std::vector<Arrival> got;
  run_to(ch, &now, 1100, &got);
  ch.set_silent(1, true);  // the first frame is on air and finishes
  run_to(ch, &now, 20000, &got);
  CHECK(got.size() == 1);
  CHECK(ch.driver_stats(1).air_tx_us == frame_airtime_us(PhyRate::dsss_1m, 100));
}

TEST_CASE("under load every frame is either delivered or lost in a collision, the same way for the same seed") {
  auto run = [](uint64_t seed, std::vector<Arrival>* got) {
    uint64_t now = 0;
    RadioChannel ch(12, clean(), air(PhyRate::dsss_2m, 1000), seed, &now);
    uint8_t f[60] = {};
    uint64_t sent = 0;
    for (uint64_t t = 0; t < 300000; t += 1000) {
      for (size_t m = 0; m < 12; ++m) {
        if ((t / 1000 + m) % 4 != 0) continue;  // every module every 4 ms: beyond what the channel carries
        f[0] = static_cast<uint8_t>(m);
        if (ch.module(m).send(f, sizeof f) == Status::ok) ++sent;
      }
      run_to(ch, &now, t + 1000, got);
    }
    run_to(ch, &now, 400000, got);
    CHECK(got->size() + ch.stats().collided == sent);
    CHECK(ch.stats().collided > 0);
    CHECK(ch.stats().refused > 0);
    CHECK(ch.air()->busy_ppm(now) > 500000);
    CHECK(ch.air()->busy_ppm(now) <= 1000000);
    return ch.stats().collided;
  };
  std::vector<Arrival> a, b, c;
  const uint64_t ca = run(3, &a), cb = run(3, &b);
  run(4, &c);
  CHECK(ca == cb);
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) CHECK((a[i].tag == b[i].tag && a[i].at_us == b[i].at_us));
  bool differs = a.size() != c.size();
  for (size_t i = 0; !differs && i < a.size(); ++i) differs = a[i].at_us != c[i].at_us;
  CHECK(differs);
}

TEST_CASE("a drifting clock runs at (1 + ppm) of world time and maps back to the first world instant") {
  uint64_t world = 5000;
  SimClock exact(&world, 5000, 300);
  SimClock fast(&world, 5000, 300, 50000);   // +50 ppm
  SimClock slow(&world, 5000, 300, -50000);  // -50 ppm
  CHECK(fast.now_us() == 300);
  world = 5000 + 1000000;
  CHECK(exact.now_us() == 300 + 1000000);
  CHECK(fast.now_us() == 300 + 1000050);
  CHECK(slow.now_us() == 300 + 999950);
  for (uint64_t d : {uint64_t{301}, uint64_t{1000350}, uint64_t{77777777}}) {
    for (const SimClock* c : {&exact, &fast, &slow}) {
      const uint64_t w = c->to_world_us(d);
      world = w;
      CHECK(c->now_us() >= d);
      world = w - 1;
      CHECK(c->now_us() < d);
    }
  }
  // Before power-on the mapping is the exact clock's.
  CHECK(fast.to_world_us(100) == exact.to_world_us(100));
}
