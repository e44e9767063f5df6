// PCNT quadrature and AS5600 encoders: configuration and angle arithmetic,
// in particular the extension of the 16-bit counter over many overflows.
#include <doctest/doctest.h>

#include <climits>
#include <cmath>
#include <random>

#include "fake_idf.hpp"
#include "sg_esp/angle_math.hpp"
#include "sg_esp/encoder_as5600.hpp"
#include "sg_esp/encoder_pcnt.hpp"

using namespace sg::esp;

namespace {

PcntEncoderConfig pcnt_config(uint32_t cpr, int limit) {
  PcntEncoderConfig c;
  c.left = PcntLegConfig{34, 35, cpr, false};
  c.right = PcntLegConfig{36, 39, cpr, true};
  c.glitch_ns = 1000;
  c.count_limit = limit;
  c.internal_pullups = false;
  return c;
}

// The angle as a whole number of counts (the driver's angle is exact to
// float rounding, far below half a count for these resolutions).
long angle_counts(float angle, uint32_t cpr) {
  return std::lround(static_cast<double>(angle) * cpr / (2.0 * M_PI)) % static_cast<long>(cpr);
}

long mod(long a, long m) { return ((a % m) + m) % m; }

pcnt_unit_handle_t unit_handle(size_t i) {
  return reinterpret_cast<pcnt_unit_handle_t>(sgfake::pcnt(i));
}

}  // namespace

TEST_CASE("pcnt: 4x quadrature with glitch filter, accumulation and watch points at both limits") {
  sgfake::reset();
  PcntEncoderHandle enc = nullptr;
  REQUIRE(pcnt_encoder_create(pcnt_config(4200, 30000), &enc) == ESP_OK);
  auto& w = sgfake::world();
  REQUIRE(w.pcnt_units.size() == 2);
  for (auto& u : w.pcnt_units) {
    CHECK(u->cfg.high_limit == 30000);
    CHECK(u->cfg.low_limit == -30000);
    CHECK(u->cfg.flags.accum_count + 0u == 1u);
    CHECK(u->glitch_ns == 1000);
    CHECK(u->watch_points.size() == 2);
    CHECK(std::find(u->watch_points.begin(), u->watch_points.end(), 30000) != u->watch_points.end());
    CHECK(std::find(u->watch_points.begin(), u->watch_points.end(), -30000) != u->watch_points.end());
    CHECK(u->enabled);
    CHECK(u->running);
    REQUIRE(u->channels.size() == 2);
    // A's edges counted with B as level, and B's with A: mirrored actions.
    auto* a = u->channels[0];
    auto* b = u->channels[1];
    CHECK(a->cfg.edge_gpio_num == b->cfg.level_gpio_num);
    CHECK(b->cfg.edge_gpio_num == a->cfg.level_gpio_num);
    CHECK(a->pos == PCNT_CHANNEL_EDGE_ACTION_DECREASE);
    CHECK(a->neg == PCNT_CHANNEL_EDGE_ACTION_INCREASE);
    CHECK(b->pos == PCNT_CHANNEL_EDGE_ACTION_INCREASE);
    CHECK(b->neg == PCNT_CHANNEL_EDGE_ACTION_DECREASE);
    for (auto* ch : {a, b}) {
      CHECK(ch->high == PCNT_CHANNEL_LEVEL_ACTION_KEEP);
      CHECK(ch->low == PCNT_CHANNEL_LEVEL_ACTION_INVERSE);
    }
  }
  // Per leg: watch points, enable, then a clear (which makes the watch points
  // effective and zeroes the accumulator), then start. Every call must be there.
  size_t from = 0;
  for (int leg = 0; leg < 2; ++leg) {
    CAPTURE(leg);
    const long watch = sgfake::find_call("pcnt_unit_add_watch_point", from);
    const long enable = sgfake::find_call("pcnt_unit_enable", from);
    const long clear = sgfake::find_call("pcnt_unit_clear_count", from);
    const long start = sgfake::find_call("pcnt_unit_start", from);
    REQUIRE(watch >= 0);
    REQUIRE(enable >= 0);
    REQUIRE(clear >= 0);
    REQUIRE(start >= 0);
    CHECK(watch < enable);
    CHECK(enable < clear);
    CHECK(clear < start);
    from = static_cast<size_t>(start) + 1;
  }
  CHECK(w.gpio_pull.empty());  // GPIO 34-39: no internal pull-ups requested
  CHECK(pcnt_encoder_delete(enc) == ESP_OK);
}

TEST_CASE("pcnt: internal pull-ups are requested explicitly when asked (ESP-IDF 6.0 no longer does it)") {
  sgfake::reset();
  PcntEncoderConfig c = pcnt_config(4200, 30000);
  c.left = PcntLegConfig{15, 16, 4200, false};
  c.right = PcntLegConfig{17, 18, 4200, true};
  c.internal_pullups = true;
  PcntEncoderHandle enc = nullptr;
  REQUIRE(pcnt_encoder_create(c, &enc) == ESP_OK);
  for (int pin : {15, 16, 17, 18}) CHECK(sgfake::world().gpio_pull.at(pin) == GPIO_PULLUP_ONLY);
  CHECK(pcnt_encoder_delete(enc) == ESP_OK);
}

TEST_CASE("pcnt: angle stays exact over thousands of counter overflows in both directions") {
  sgfake::reset();
  const uint32_t cpr = 4200;
  const int limit = 97;  // tiny limit: an overflow every few dozen counts
  PcntEncoderHandle enc = nullptr;
  REQUIRE(pcnt_encoder_create(pcnt_config(cpr, limit), &enc) == ESP_OK);
  sg::EncoderInput& in = pcnt_encoder_input(enc);

  std::mt19937 rng(12345);
  std::uniform_int_distribution<long> step(-300, 900);  // mostly forward, sometimes back
  long total = 0;
  for (int i = 0; i < 3000; ++i) {
    const long n = step(rng);
    sgfake::pcnt_turn(unit_handle(0), n);
    total += n;
    float angle = -1.0f;
    REQUIRE(in.read_angle(sg::Side::left, &angle) == sg::Status::ok);
    REQUIRE(angle >= 0.0f);
    REQUIRE(angle < kTwoPi);
    REQUIRE(angle_counts(angle, cpr) == mod(total, cpr));
  }
  // The counter did wrap, many times, and the driver's accumulator carried it.
  CHECK(sgfake::pcnt(0)->overflow_events > 1000);
  CHECK(pcnt_encoder_delete(enc) == ESP_OK);
}

TEST_CASE("pcnt: infrequent reads and the 32-bit wrap of the accumulated count") {
  sgfake::reset();
  const uint32_t cpr = 1000;
  PcntEncoderHandle enc = nullptr;
  REQUIRE(pcnt_encoder_create(pcnt_config(cpr, 30000), &enc) == ESP_OK);
  sg::EncoderInput& in = pcnt_encoder_input(enc);
  float angle = 0.0f;
  REQUIRE(in.read_angle(sg::Side::left, &angle) == sg::Status::ok);

  // Put the driver's accumulator just below INT_MAX (as after days of running),
  // take that as the new reference, then cross the wrap between two reads.
  sgfake::pcnt(0)->accum = INT_MAX - 40000;
  REQUIRE(in.read_angle(sg::Side::left, &angle) == sg::Status::ok);
  const long base = angle_counts(angle, cpr);
  sgfake::pcnt_turn(unit_handle(0), 123457);  // several 30000-overflows and the int wrap
  REQUIRE(in.read_angle(sg::Side::left, &angle) == sg::Status::ok);
  CHECK(angle_counts(angle, cpr) == mod(base + 123457, cpr));
  CHECK(pcnt_encoder_delete(enc) == ESP_OK);
}

TEST_CASE("pcnt: an inverted leg counts the other way; a failed read leaves the angle alone") {
  sgfake::reset();
  const uint32_t cpr = 4200;
  PcntEncoderHandle enc = nullptr;
  REQUIRE(pcnt_encoder_create(pcnt_config(cpr, 30000), &enc) == ESP_OK);
  sg::EncoderInput& in = pcnt_encoder_input(enc);
  sgfake::pcnt_turn(unit_handle(1), 1050);  // a quarter turn
  float angle = 0.0f;
  REQUIRE(in.read_angle(sg::Side::right, &angle) == sg::Status::ok);
  CHECK(angle_counts(angle, cpr) == static_cast<long>(cpr - 1050));

  float untouched = 42.0f;
  sgfake::fail_next("pcnt_unit_get_count", ESP_FAIL);
  CHECK(in.read_angle(sg::Side::left, &untouched) == sg::Status::io_error);
  CHECK(untouched == 42.0f);
  CHECK(in.read_angle(static_cast<sg::Side>(7), &untouched) == sg::Status::bad_field);
  CHECK(in.read_angle(sg::Side::left, nullptr) == sg::Status::bad_field);
  CHECK(pcnt_encoder_delete(enc) == ESP_OK);
}

TEST_CASE("pcnt: invalid configurations are refused") {
  sgfake::reset();
  PcntEncoderHandle enc = nullptr;
  CHECK(pcnt_encoder_create(pcnt_config(0, 30000), &enc) == ESP_ERR_INVALID_ARG);
  CHECK(pcnt_encoder_create(pcnt_config(4200, 40000), &enc) == ESP_ERR_INVALID_ARG);
  sgfake::fail_next("pcnt_unit_add_watch_point", ESP_ERR_NOT_FOUND);
  CHECK(pcnt_encoder_create(pcnt_config(4200, 30000), &enc) == ESP_ERR_NOT_FOUND);
  for (auto& u : sgfake::world().pcnt_units) CHECK(u->deleted);
}

TEST_CASE("angle math: the last count maps below 2*pi and wrap_add is a true modulo") {
  CHECK(counts_to_rad(4095, 4096) < kTwoPi);
  CHECK(counts_to_rad(0, 4096) == 0.0f);
  CHECK(wrap_add(0, -1, 4096) == 4095u);
  CHECK(wrap_add(4095, 1, 4096) == 0u);
  CHECK(wrap_add(10, -4096 * 3 - 11, 4096) == 4095u);
}

TEST_CASE("as5600: one bus per leg, 0x36 at 400 kHz, RAW_ANGLE read as 12 bits") {
  sgfake::reset();
  As5600EncoderConfig c;
  c.left = As5600LegConfig{0, 21, 22, 0, false};
  c.right = As5600LegConfig{1, 18, 19, 1000, true};
  As5600EncoderHandle enc = nullptr;
  REQUIRE(as5600_encoder_create(c, &enc) == ESP_OK);
  auto& w = sgfake::world();
  REQUIRE(w.i2c_buses.size() == 2);
  CHECK(w.i2c_buses[0]->cfg.i2c_port == 0);
  CHECK(w.i2c_buses[1]->cfg.i2c_port == 1);
  CHECK(w.i2c_buses[0]->cfg.sda_io_num == 21);
  CHECK(w.i2c_buses[0]->cfg.scl_io_num == 22);
  CHECK(w.i2c_buses[0]->cfg.clk_source == I2C_CLK_SRC_DEFAULT);
  REQUIRE(w.i2c_devs.size() == 2);
  for (auto& d : w.i2c_devs) {
    CHECK(d->cfg.device_address == 0x36);
    CHECK(d->cfg.dev_addr_length == I2C_ADDR_BIT_LEN_7);
    CHECK(d->cfg.scl_speed_hz == 400000u);
  }

  // Upper nibble of 0x0C is not part of the angle.
  w.i2c_devs[0]->regs[0x0C] = 0xF5;
  w.i2c_devs[0]->regs[0x0D] = 0x12;
  w.i2c_devs[0]->regs[0x0E] = 0x77;  // scaled ANGLE: must not be used
  sg::EncoderInput& in = as5600_encoder_input(enc);
  float angle = 0.0f;
  REQUIRE(in.read_angle(sg::Side::left, &angle) == sg::Status::ok);
  CHECK(angle_counts(angle, 4096) == 0x512);
  CHECK(w.i2c_devs[0]->last_timeout_ms == c.timeout_ms);

  // Right: zero offset 1000 and inverted: raw 1100 is 100 counts "backwards".
  w.i2c_devs[1]->regs[0x0C] = 1100 >> 8;
  w.i2c_devs[1]->regs[0x0D] = 1100 & 0xFF;
  REQUIRE(in.read_angle(sg::Side::right, &angle) == sg::Status::ok);
  CHECK(angle_counts(angle, 4096) == 4096 - 100);

  float untouched = 9.0f;
  w.i2c_devs[1]->fail = ESP_ERR_TIMEOUT;
  CHECK(in.read_angle(sg::Side::right, &untouched) == sg::Status::timeout);
  CHECK(untouched == 9.0f);
  CHECK(as5600_encoder_delete(enc) == ESP_OK);
  for (auto& b : w.i2c_buses) CHECK(b->deleted);
}

TEST_CASE("as5600: both legs on one controller is refused (the address is fixed)") {
  sgfake::reset();
  As5600EncoderConfig c;
  c.left = As5600LegConfig{0, 21, 22, 0, false};
  c.right = As5600LegConfig{0, 18, 19, 0, false};
  As5600EncoderHandle enc = nullptr;
  CHECK(as5600_encoder_create(c, &enc) == ESP_ERR_INVALID_ARG);
  CHECK(sgfake::world().calls.empty());
}
