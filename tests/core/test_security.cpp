#include <doctest/doctest.h>

#include <memory>

#include "test_kit.hpp"
#include "sg/module.hpp"

using namespace sgtest;
using sg::proto::RadioCommand;
using sg::proto::RadioControl;
using sg::proto::RadioOp;
using sg::proto::Stat;

namespace {

struct Rig : LoneModule {
  std::unique_ptr<sg::Module> mod;
  Rig() {
    provision(store, 0);
    boot();
  }
  void boot() {
    mod = std::make_unique<sg::Module>(sg::ModuleConfig{}, clock, pwm, enc, radio, store);
    REQUIRE(mod->begin() == sg::Status::ok);
  }
  void push(const Bytes& f) {
    radio.hear(f);
    mod->poll();
  }
};

RadioControl arm() {
  RadioControl c;
  c.op = RadioOp::arm;
  c.target = 0;
  return c;
}

RadioCommand cmd(uint16_t v) {
  RadioCommand c;
  c.tick = 5;
  c.period_us = 75000;
  c.state = 1;
  c.first = 0;
  c.cmp.size = 2;
  c.cmp.data[0] = v;
  c.cmp.data[1] = v;
  return c;
}

}  // namespace

TEST_CASE("a replayed frame is counted and changes nothing") {
  Rig r;
  r.push(seal(arm(), 3, 1));
  const Bytes first = seal(cmd(900), 3, 2);
  r.push(first);
  REQUIRE(r.pwm.comparator(sg::Side::left) == 900);
  r.push(seal(cmd(1000), 3, 3));
  REQUIRE(r.pwm.comparator(sg::Side::left) == 1000);
  r.push(first);  // an attacker replays the older command
  CHECK(r.pwm.comparator(sg::Side::left) == 1000);
  CHECK(r.mod->stat(Stat::radio_replayed) == 1);
  r.push(seal(cmd(1100), 2, 99));  // an older epoch, however large the counter
  CHECK(r.pwm.comparator(sg::Side::left) == 1000);
  CHECK(r.mod->stat(Stat::radio_replayed) == 2);
}

TEST_CASE("forged, foreign and malformed frames are counted and change nothing") {
  Rig r;
  r.push(seal(arm(), 3, 1));
  r.push(seal(cmd(900), 3, 2));
  Bytes forged = seal(cmd(1500), 3, 3);
  forged[forged.size() - 9] ^= 0x01;  // flip a body bit: tag no longer matches
  r.push(forged);
  sg::Identity other = test_identity(0);
  other.key[0] ^= 0xFF;
  r.push(seal(cmd(1500), 3, 4, 254, other));  // right network, wrong key
  CHECK(r.mod->stat(Stat::radio_bad_tag) == 2);
  sg::Identity foreign = test_identity(0);
  foreign.network_id = 1;
  r.push(seal(cmd(1500), 3, 5, 254, foreign));
  r.push(Bytes{1, 2, 3});
  CHECK(r.mod->stat(Stat::radio_malformed) == 2);
  CHECK(r.pwm.comparator(sg::Side::left) == 900);
  // the rejected counters were never accepted: the genuine frame 3 still works
  r.push(seal(cmd(1000), 3, 3));
  CHECK(r.pwm.comparator(sg::Side::left) == 1000);
}

TEST_CASE("after a reboot only coordinator epochs strictly above the persisted one are trusted") {
  Rig r;
  r.push(seal(arm(), 3, 1));
  CHECK(stored_u32(r.store, sg::StoreKey::peer_epoch) == 3);
  const uint32_t own_epoch = r.mod->epoch();
  r.boot();
  CHECK(r.mod->epoch() == own_epoch + 1);  // its own epoch moves on too
  r.push(seal(arm(), 3, 1000));            // same coordinator session: could be a recording
  CHECK_FALSE(r.mod->armed());
  CHECK(r.mod->stat(Stat::radio_replayed) == 1);
  r.push(seal(arm(), 4, 0));
  CHECK(r.mod->armed());
  CHECK(stored_u32(r.store, sg::StoreKey::peer_epoch) == 4);
}

TEST_CASE("reports from other modules are ignored quietly") {
  Rig r;
  sg::proto::RadioReport rep;
  r.push(seal(rep, 9, 1, 5));
  CHECK(r.mod->stat(Stat::radio_malformed) == 0);
  CHECK(r.mod->stat(Stat::radio_rx) == 0);
}

TEST_CASE("an unprovisioned module stays silent and disarmed") {
  LoneModule dev;
  auto& [now_us, clock, pwm, enc, radio, store] = dev;
  sg::Module m(sg::ModuleConfig{}, clock, pwm, enc, radio, store);
  REQUIRE(m.begin() == sg::Status::ok);
  CHECK_FALSE(m.provisioned());
  radio.hear(seal(arm(), 3, 1));
  m.poll();
  for (int i = 0; i < 100; ++i) {
    now_us += 1000;
    m.update();
  }
  CHECK(radio.sent.empty());
  CHECK_FALSE(m.armed());
  CHECK(pwm.comparator(sg::Side::left) == 0);
}
