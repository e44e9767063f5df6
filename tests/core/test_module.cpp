#include <doctest/doctest.h>

#include <memory>

#include "test_kit.hpp"
#include "sg/fast_math.hpp"
#include "sg/module.hpp"

using namespace sgtest;
using sg::proto::RadioCommand;
using sg::proto::RadioControl;
using sg::proto::RadioOp;

namespace {

struct Rig : LoneModule {
  sg::ModuleConfig cfg;
  std::unique_ptr<sg::Module> mod;
  uint32_t epoch = 7;
  uint32_t counter = 1;

  explicit Rig(uint8_t id = 3) {
    provision(store, id);
    boot();
  }
  void boot() {
    mod = std::make_unique<sg::Module>(cfg, clock, pwm, enc, radio, store);
    REQUIRE(mod->begin() == sg::Status::ok);
  }
  template <class M>
  void deliver(const M& m) {
    radio.hear(seal(m, epoch, counter++));
    mod->poll();
  }
  void control(RadioOp op, uint8_t target = 3, uint16_t bl = 0, uint16_t br = 0) {
    RadioControl c;
    c.op = op;
    c.target = target;
    c.base_left = bl;
    c.base_right = br;
    deliver(c);
  }
  void command(uint16_t left, uint16_t right, uint32_t period_us = 75000, uint8_t state = 1, uint32_t tick = 1) {
    RadioCommand c;
    c.tick = tick;
    c.period_us = period_us;
    c.state = state;
    c.first = 0;
    c.cmp.size = 8;
    for (int i = 0; i < 8; ++i) c.cmp.data[i] = 111;
    c.cmp.data[6] = left;  // module 3 = nodes 6, 7
    c.cmp.data[7] = right;
    deliver(c);
  }
  void advance(uint64_t us) {
    for (uint64_t t = 0; t < us; t += 1000) {
      now_us += 1000;
      mod->update();
    }
  }
};

}  // namespace

TEST_CASE("module boots disarmed with both legs at 0 and ignores commands until armed") {
  Rig r;
  CHECK(r.pwm.comparator(sg::Side::left) == 0);
  CHECK(r.pwm.comparator(sg::Side::right) == 0);
  CHECK_FALSE(r.mod->armed());
  r.command(900, 1100);
  CHECK(r.pwm.comparator(sg::Side::left) == 0);
  r.control(RadioOp::arm);
  CHECK(r.mod->armed());
  r.command(900, 1100);
  CHECK(r.pwm.comparator(sg::Side::left) == 900);
  CHECK(r.pwm.comparator(sg::Side::right) == 1100);
  CHECK(r.mod->applied_comparator(sg::Side::right) == 1100);
  CHECK(r.mod->last_tick() == 1);
  r.command(2500, 3000);  // above TOP: clamped, never passed through
  CHECK(r.pwm.comparator(sg::Side::left) == 2000);
  CHECK(r.pwm.comparator(sg::Side::right) == 2000);
}

TEST_CASE("fail-safe: holds the last command for at most 3 missed ticks, then 0 until armed") {
  for (uint32_t period : {75000u, 20000u, 100000u}) {
    CAPTURE(period);
    Rig r;
    r.control(RadioOp::arm);
    r.command(900, 1100, period);
    const uint64_t t0 = r.now_us;
    const uint64_t hold = r.mod->failsafe_deadline_us() - t0;
    CHECK(hold >= 3 * period);        // three missed ticks are tolerated
    CHECK(hold < 4 * period);         // a fourth is not
    CHECK(hold < 500000);             // and never more than 500 ms
    while (r.now_us + 1000 < t0 + hold) {
      r.now_us += 1000;
      r.mod->update();
      REQUIRE(r.pwm.comparator(sg::Side::left) == 900);
    }
    r.advance(2000);
    CHECK(r.pwm.comparator(sg::Side::left) == 0);
    CHECK(r.pwm.comparator(sg::Side::right) == 0);
    CHECK(r.mod->failsafe());
    CHECK(r.now_us - t0 <= 500000);
    r.command(900, 1100, period);  // commands alone do not restart it
    CHECK(r.pwm.comparator(sg::Side::left) == 0);
    r.control(RadioOp::arm);
    CHECK_FALSE(r.mod->failsafe());
    CHECK(r.pwm.comparator(sg::Side::left) == 0);  // the stale command is not resumed
    r.command(950, 1050, period);
    CHECK(r.pwm.comparator(sg::Side::left) == 950);
  }
}

TEST_CASE("fail-safe: a frame addressed to other modules is no sign of life") {
  Rig r;
  r.control(RadioOp::arm);
  r.command(900, 1100);
  RadioCommand other;
  other.tick = 2;
  other.period_us = 75000;
  other.first = 64;  // nodes 64.. : not module 3
  other.cmp.size = 4;
  for (int i = 0; i < 30; ++i) {
    r.advance(20000);
    r.deliver(other);
  }
  CHECK(r.mod->failsafe());
  CHECK(r.pwm.comparator(sg::Side::left) == 0);
}

TEST_CASE("emergency stop latches from control or command state, persists, and only arm clears it") {
  Rig r;
  r.control(RadioOp::arm);
  r.command(900, 1100);
  r.command(900, 1100, 75000, sg::proto::StateFlag::estop);
  CHECK(r.mod->estopped());
  CHECK(r.pwm.comparator(sg::Side::left) == 0);
  r.command(900, 1100);
  CHECK(r.pwm.comparator(sg::Side::left) == 0);
  CHECK(stored_u32(r.store, sg::StoreKey::estop) == 1);
  r.boot();  // survives a reboot
  CHECK(r.mod->estopped());
  r.epoch = 8;  // the coordinator's next session
  r.control(RadioOp::arm);
  CHECK_FALSE(r.mod->estopped());
  CHECK(stored_u32(r.store, sg::StoreKey::estop) == 0);
  r.control(RadioOp::estop, sg::kBroadcastId);
  CHECK(r.mod->estopped());
}

TEST_CASE("deactivated: base comparators, silent, deaf to all but reactivate and estop") {
  Rig r;
  r.control(RadioOp::arm);
  r.command(900, 1100);
  r.advance(50000);
  const size_t reports = r.radio.sent.size();
  CHECK(reports > 0);
  r.control(RadioOp::deactivate, 3, 700, 800);
  CHECK(r.mod->deactivated());
  CHECK(r.pwm.comparator(sg::Side::left) == 700);
  CHECK(r.pwm.comparator(sg::Side::right) == 800);
  for (int i = 0; i < 10; ++i) {
    r.command(1500, 1500);  // ignored, but keeps the fail-safe fed
    r.advance(50000);
  }
  CHECK(r.pwm.comparator(sg::Side::left) == 700);
  CHECK_FALSE(r.mod->failsafe());
  CHECK(r.radio.sent.size() == reports);  // sends nothing
  r.control(RadioOp::arm);  // ignored while deactivated
  r.control(RadioOp::reactivate);
  CHECK_FALSE(r.mod->deactivated());
  // Rejoining does not stop the legs: they hold the bases until a fresh command...
  CHECK(r.pwm.comparator(sg::Side::left) == 700);
  CHECK(r.pwm.comparator(sg::Side::right) == 800);
  r.advance(100000);
  CHECK(r.pwm.comparator(sg::Side::left) == 700);
  r.command(1234, 1300);
  CHECK(r.pwm.comparator(sg::Side::left) == 1234);
  r.control(RadioOp::deactivate, 3, 700, 800);
  r.control(RadioOp::estop, 3);  // deliberate deviation from the paper: a stop always stops
  CHECK(r.pwm.comparator(sg::Side::left) == 0);
}

TEST_CASE("a reactivated module that hears no command stops like any other") {
  Rig r;
  r.control(RadioOp::arm);
  r.command(900, 1100);
  r.control(RadioOp::deactivate, 3, 700, 800);
  r.control(RadioOp::reactivate);
  CHECK(r.pwm.comparator(sg::Side::left) == 700);
  r.advance(500000);  // no command for 500 ms: the held bases are dropped by the fail-safe
  CHECK(r.mod->failsafe());
  CHECK(r.pwm.comparator(sg::Side::left) == 0);
  CHECK(r.pwm.comparator(sg::Side::right) == 0);
}

TEST_CASE("reports carry the angles, status and last tick at the report period") {
  Rig r;
  r.enc.set(sg::Side::left, 1.0f);
  r.enc.set(sg::Side::right, 4.0f);
  r.control(RadioOp::arm);
  r.command(900, 1100, 75000, 1, 42);
  r.advance(r.cfg.report_period_us);  // the first report is due at boot
  r.radio.sent.clear();
  r.advance(r.cfg.report_period_us * 10);
  CHECK(r.radio.sent.size() == 10);
  sg::proto::RadioHeader h;
  const uint8_t* body = nullptr;
  size_t blen = 0;
  const sg::Identity id = test_identity(3);
  REQUIRE(sg::radio_open(r.radio.sent.back().data(), r.radio.sent.back().size(), id.key, id.network_id, &h, &body,
                         &blen) == sg::Status::ok);
  sg::proto::RadioReport rep;
  REQUIRE(sg::proto::decode(body, blen, &rep) == sg::Status::ok);
  CHECK(h.sender == 3);
  CHECK(rep.tick == 42);
  CHECK(rep.angle_left == sg::rad_to_counts(1.0f));
  CHECK(rep.angle_right == sg::rad_to_counts(4.0f));
  CHECK((rep.status & sg::proto::ModuleStatusFlag::armed) != 0);
  r.enc.fail(sg::Side::right);
  r.advance(r.cfg.report_period_us);
  REQUIRE(sg::radio_open(r.radio.sent.back().data(), r.radio.sent.back().size(), id.key, id.network_id, &h, &body,
                         &blen) == sg::Status::ok);
  REQUIRE(sg::proto::decode(body, blen, &rep) == sg::Status::ok);
  CHECK((rep.status & sg::proto::ModuleStatusFlag::encoder_fault) != 0);
  CHECK(rep.angle_right == sg::rad_to_counts(4.0f));  // last good angle
}
