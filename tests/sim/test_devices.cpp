// PWM, store and clock models.
#include <doctest/doctest.h>

#include <cstring>
#include <vector>

#include "sg/sim/sim_devices.hpp"

using namespace sg::sim;
using sg::Side;
using sg::Status;
using sg::StoreKey;

TEST_CASE("PWM accepts 0..TOP and rejects anything above, leaving the output unchanged") {
  SimPwm pwm;
  REQUIRE(pwm.set_comparator(Side::left, 1500) == Status::ok);
  REQUIRE(pwm.set_comparator(Side::right, 2000) == Status::ok);
  CHECK(pwm.set_comparator(Side::left, 2001) == Status::bad_field);
  CHECK(pwm.comparator(Side::left) == 1500);
  CHECK(pwm.duty(Side::left) == doctest::Approx(0.75));
  CHECK(pwm.duty(Side::right) == doctest::Approx(1.0));
  CHECK(pwm.rejected_writes() == 1);
}

TEST_CASE("store: not_found, round trip, short buffer, replacement and refused save") {
  SimStore st;
  uint8_t buf[8];
  size_t len = 99;
  CHECK(st.load(StoreKey::boot_epoch, buf, sizeof buf, &len) == Status::not_found);
  const uint8_t a[4] = {1, 2, 3, 4};
  REQUIRE(st.save(StoreKey::boot_epoch, a, sizeof a) == Status::ok);
  REQUIRE(st.load(StoreKey::boot_epoch, buf, sizeof buf, &len) == Status::ok);
  CHECK(len == 4);
  CHECK(std::memcmp(buf, a, 4) == 0);
  CHECK(st.load(StoreKey::boot_epoch, buf, 3, &len) == Status::buffer_too_small);
  const uint8_t b[2] = {9, 9};
  st.fail_next_save();
  CHECK(st.save(StoreKey::boot_epoch, b, sizeof b) == Status::store_error);
  REQUIRE(st.load(StoreKey::boot_epoch, buf, sizeof buf, &len) == Status::ok);
  CHECK(len == 4);  // the failed save changed nothing
  REQUIRE(st.save(StoreKey::boot_epoch, b, sizeof b) == Status::ok);
  REQUIRE(st.load(StoreKey::boot_epoch, buf, sizeof buf, &len) == Status::ok);
  CHECK(len == 2);
  static uint8_t big[SimStore::kMaxRecord + 1];
  CHECK(st.save(StoreKey::calibration, big, sizeof big) == Status::store_error);
}

TEST_CASE("clock: offset at power-on, restarts near zero when powered on later") {
  uint64_t world = 0;
  SimClock first(&world, 0, 1234);
  CHECK(first.now_us() == 1234);
  world = 5000000;
  CHECK(first.now_us() == 5001234);
  SimClock rebooted(&world, world, 10);
  CHECK(rebooted.now_us() == 10);
  world += 500;
  CHECK(rebooted.now_us() == 510);
  CHECK(rebooted.to_world_us(510) == world);
  CHECK(first.to_world_us(1234) == 0);
}

TEST_CASE("store: a planned power cut fails that save, keeps the old record or tears it, and unpowers only its device") {
  for (const bool torn : {false, true}) {
    PowerCutPlan plan;
    SimStore a(&plan, -1), b(&plan, 4);
    const uint8_t old_v[4] = {1, 1, 1, 1}, new_v[4] = {2, 2, 2, 2};
    REQUIRE(a.save(StoreKey::boot_epoch, old_v, 4) == Status::ok);  // save 0
    REQUIRE(b.save(StoreKey::boot_epoch, old_v, 4) == Status::ok);  // save 1
    plan.torn = torn;
    plan.cut_at = 2;
    CHECK(b.save(StoreKey::boot_epoch, new_v, 4) == Status::store_error);
    CHECK(plan.cut_device == 4);
    CHECK_FALSE(b.powered());
    CHECK(a.powered());
    uint8_t buf[8];
    size_t len = 0;
    REQUIRE(b.load(StoreKey::boot_epoch, buf, sizeof buf, &len) == Status::ok);
    CHECK(len == (torn ? 2u : 4u));
    CHECK(buf[0] == (torn ? 2 : 1));
    CHECK(b.save(StoreKey::boot_epoch, new_v, 4) == Status::store_error);  // dead until powered on
    b.set_powered(true);
    CHECK(b.save(StoreKey::boot_epoch, new_v, 4) == Status::ok);
    CHECK(plan.saves == 4);
  }
}

TEST_CASE("store: every save fails while told to; erase removes a record") {
  SimStore st;
  const uint8_t v[1] = {7};
  st.set_fail_saves(true);
  CHECK(st.save(StoreKey::estop, v, 1) == Status::store_error);
  CHECK(st.save(StoreKey::estop, v, 1) == Status::store_error);
  st.set_fail_saves(false);
  REQUIRE(st.save(StoreKey::estop, v, 1) == Status::ok);
  st.erase(StoreKey::estop);
  uint8_t buf[4];
  size_t len = 0;
  CHECK(st.load(StoreKey::estop, buf, sizeof buf, &len) == Status::not_found);
  CHECK(st.saves() == 1);
}

TEST_CASE("PWM counts the values it took; memory serial carries bytes both ways") {
  SimPwm pwm;
  REQUIRE(pwm.set_comparator(Side::left, 10) == Status::ok);
  CHECK(pwm.set_comparator(Side::right, 5000) == Status::bad_field);
  CHECK(pwm.writes() == 1);
  MemorySerial s;
  s.in = {1, 2, 3};
  uint8_t buf[2];
  CHECK(s.read(buf, sizeof buf) == 2);
  CHECK(buf[1] == 2);
  CHECK(s.read(buf, sizeof buf) == 1);
  const uint8_t out[2] = {9, 8};
  REQUIRE(s.write(out, 2) == Status::ok);
  CHECK(s.out == std::vector<uint8_t>{9, 8});
}
