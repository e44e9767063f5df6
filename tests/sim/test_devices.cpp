// PWM, store and clock models.
#include <doctest/doctest.h>

#include <cstring>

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
