// Only the host restarts the collective: after a fail-safe forced by a
// jammer or after an emergency stop, legs move again when the host arms,
// or, for a fail-safe only, when the host's re-arm policy forgives its length.
#include <doctest/doctest.h>

#include <string>

#include "sg/coordinator.hpp"
#include "sg/module.hpp"
#include "sg/sim/world.hpp"
#include "table_builder.hpp"
#include "test_kit.hpp"

using namespace sgtest;
namespace proto = sg::proto;
using sg::Status;

namespace {

/// Three modules in the kit's rig: an instant, lossless channel, the
/// firmware's default configs (75 ms tick, fail-safe after 3.5 ticks, missing
/// after 4), legs motionless so that a leg's comparator alone shows whether it
/// moves.
sg::sim::WorldOptions rearm_options() { return rig_options(3); }

constexpr uint16_t kBase = 1000;

struct Rig {
  MemorySerial serial;
  sg::sim::World world;
  uint16_t seq = 1;

  Rig() : world(rearm_options(), serial, nullptr) {
    REQUIRE(world.begin() == Status::ok);
    upload(make_table(3, 0, {kBase, kBase, kBase, kBase, kBase, kBase}, {}));
    request(proto::RunControl{proto::RunOp::start});
    run_ms(400);
    for (size_t m = 0; m < 3; ++m) REQUIRE(moving(m));
  }
  sg::Coordinator& coord() { return world.coordinator(); }
  void run_ms(uint64_t ms) {
    const uint64_t until = world.now_us() + ms * 1000;
    while (world.now_us() < until) world.step();
  }
  /// Sends a request and returns its status (ok for an ack, the nack's otherwise).
  template <class M>
  Status request(const M& m) {
    drain_frames(serial);
    const uint16_t s = seq++;
    send_request(serial, m, s);
    coord().poll();
    for (const OutFrame& f : drain_frames(serial)) {
      if (f.seq != s || f.msg_id == proto::Telemetry::kId) continue;
      if (f.msg_id == proto::Ack::kId) return Status::ok;
      proto::Nack n;
      REQUIRE(f.msg_id == proto::Nack::kId);
      REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &n) == Status::ok);
      return n.status;
    }
    FAIL("no reply");
    return Status::ok;
  }
  void upload(const Bytes& blob) {
    proto::TableBegin b;
    b.total_len = static_cast<uint32_t>(blob.size());
    b.hash = sg::crc32c(blob.data(), blob.size());
    REQUIRE(request(b) == Status::ok);
    proto::TableChunk c;
    c.offset = 0;
    c.data.size = static_cast<uint16_t>(blob.size());
    std::copy(blob.begin(), blob.end(), c.data.data);
    REQUIRE(request(c) == Status::ok);
    proto::TableCommit cm;
    cm.hash = b.hash;
    REQUIRE(request(cm) == Status::ok);
  }
  Status policy_ms(uint32_t ms) { return request(proto::RearmPolicy{ms}); }
  void arm() { REQUIRE(request(proto::RunControl{proto::RunOp::arm}) == Status::ok); }
  /// A jammer near the collective: every module's link is cut both ways.
  void jam(bool on) {
    for (size_t m = 0; m < 3; ++m) world.radio().set_cut(m, on);
  }
  bool moving(size_t m) {
    return world.pwm(m).comparator(sg::Side::left) == kBase && world.pwm(m).comparator(sg::Side::right) == kBase;
  }
  bool stopped(size_t m) {
    return world.pwm(m).comparator(sg::Side::left) == 0 && world.pwm(m).comparator(sg::Side::right) == 0;
  }
};

}  // namespace

TEST_CASE("a jammer's cut stops the legs, and they stay at 0 after it until the host arms") {
  Rig r;
  REQUIRE(r.coord().rearm_max_failsafe_ms() == 0);  // the default: never on its own
  r.jam(true);
  r.run_ms(600);
  for (size_t m = 0; m < 3; ++m) {
    CHECK(r.world.module(m).failsafe());
    CHECK(r.stopped(m));
  }
  r.jam(false);
  r.run_ms(3000);  // the link is back; the coordinator runs on and hears every module
  CHECK(r.coord().running());
  for (size_t m = 0; m < 3; ++m) {
    CAPTURE(m);
    CHECK(r.world.module(m).failsafe());
    CHECK(r.stopped(m));
    CHECK((r.coord().module_status(m) & proto::ModuleStatusFlag::failsafe) != 0);
  }
  r.arm();
  r.run_ms(400);
  for (size_t m = 0; m < 3; ++m) {
    CAPTURE(m);
    CHECK(r.world.module(m).armed());
    CHECK(r.moving(m));
  }
}

TEST_CASE("with a re-arm policy of N ms a shorter fail-safe resumes by itself, a longer one does not") {
  Rig r;
  REQUIRE(r.policy_ms(1000) == Status::ok);
  REQUIRE(r.policy_ms(1000) == Status::ok);  // idempotent: the same policy again is taken
  CHECK(r.coord().rearm_max_failsafe_ms() == 1000);

  r.jam(true);
  r.run_ms(500);  // longer than the fail-safe's hold (262 ms), shorter than the policy
  for (size_t m = 0; m < 3; ++m) CHECK(r.stopped(m));
  r.jam(false);
  r.run_ms(400);
  for (size_t m = 0; m < 3; ++m) {
    CAPTURE(m);
    CHECK(r.world.module(m).armed());
    CHECK(r.moving(m));
  }

  r.jam(true);
  r.run_ms(1500);  // longer than the policy forgives
  r.jam(false);
  r.run_ms(3000);
  for (size_t m = 0; m < 3; ++m) {
    CAPTURE(m);
    CHECK(r.world.module(m).failsafe());
    CHECK(r.stopped(m));
  }
  r.arm();
  r.run_ms(400);
  for (size_t m = 0; m < 3; ++m) CHECK(r.moving(m));
}

TEST_CASE("a policy above the limit is refused and changes nothing") {
  Rig r;
  REQUIRE(r.policy_ms(250) == Status::ok);
  CHECK(r.policy_ms(proto::kRearmMaxFailsafeMs + 1) == Status::bad_field);
  CHECK(r.coord().rearm_max_failsafe_ms() == 250);
  REQUIRE(r.policy_ms(0) == Status::ok);
  CHECK(r.coord().rearm_max_failsafe_ms() == 0);
}

TEST_CASE("an estop is never cleared automatically, whatever the policy; only the host's arm clears it") {
  Rig r;
  REQUIRE(r.policy_ms(proto::kRearmMaxFailsafeMs) == Status::ok);

  SUBCASE("the coordinator's estop") {
    REQUIRE(r.request(proto::RunControl{proto::RunOp::estop}) == Status::ok);
    r.run_ms(3000);
    CHECK(r.coord().estopped());
    CHECK(r.request(proto::RunControl{proto::RunOp::start}) == Status::estop_latched);
    for (size_t m = 0; m < 3; ++m) {
      CHECK(r.world.module(m).estopped());
      CHECK(r.stopped(m));
    }
    r.arm();
    REQUIRE(r.request(proto::RunControl{proto::RunOp::start}) == Status::ok);
    r.run_ms(400);
    for (size_t m = 0; m < 3; ++m) CHECK(r.moving(m));
  }
  SUBCASE("a module's own latched estop, found at its boot into a running collective") {
    // Module 1 was stopped before it lost power: the latch is on its flash.
    REQUIRE(sg::save_u32(r.world.store(1), sg::StoreKey::estop, 1) == Status::ok);
    REQUIRE(r.world.power_on_module(1) == Status::ok);
    r.run_ms(3000);
    CHECK(r.coord().running());
    CHECK(r.world.module(1).estopped());
    CHECK(r.stopped(1));
    CHECK((r.coord().module_status(1) & proto::ModuleStatusFlag::estop) != 0);
    CHECK(stored_u32(r.world.store(1), sg::StoreKey::estop) == 1);
    CHECK(r.moving(0));
    CHECK(r.moving(2));
    r.arm();
    r.run_ms(400);
    CHECK_FALSE(r.world.module(1).estopped());
    CHECK(r.moving(1));
    CHECK(stored_u32(r.world.store(1), sg::StoreKey::estop) == 0);
  }
}

TEST_CASE("the host's arm reaches a module that missed its burst, once it is heard again") {
  Rig r;
  r.jam(true);
  r.run_ms(600);
  r.world.radio().set_cut(0, false);
  r.world.radio().set_cut(2, false);
  r.arm();  // module 1 is still cut off: the whole burst misses it
  r.run_ms(400);
  CHECK(r.moving(0));
  CHECK(r.moving(2));
  CHECK(r.stopped(1));
  r.world.radio().set_cut(1, false);
  r.run_ms(400);
  CHECK(r.world.module(1).armed());
  CHECK(r.moving(1));
  // Once it reported armed the host's arm is spent: a new fail-safe waits again.
  r.world.radio().set_cut(1, true);
  r.run_ms(600);
  r.world.radio().set_cut(1, false);
  r.run_ms(2000);
  CHECK(r.stopped(1));
  CHECK(r.moving(0));
}

TEST_CASE("a module that boots into the running collective joins it: a reboot is not a stop") {
  Rig r;
  REQUIRE(r.world.power_on_module(2) == Status::ok);
  r.run_ms(800);
  CHECK(r.world.module(2).armed());
  CHECK(r.moving(2));
}
