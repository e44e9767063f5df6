// The hand-written runtime: CRC-32C, COBS, SipHash-2-4 against published or
// independently produced values, and the framing edge cases.
#include <doctest/doctest.h>

#include <cstring>
#include <vector>

#include "common.hpp"
#include "sg/cobs.hpp"
#include "sg/crc32c.hpp"
#include "sg/radio_frame.hpp"
#include "sg/serial_frame.hpp"
#include "sg/siphash.hpp"

using namespace sg;
using namespace sg::proto;

TEST_CASE("CRC-32C: check value and the crc32c package's values, one-shot and incremental") {
  const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK(crc32c(check, sizeof check) == 0xE3069283u);
  const json::Value doc = pt::load("cobs_crc.json");
  const json::Value& vs = doc["crc32c"];
  REQUIRE(vs.size() > 10);
  for (size_t i = 0; i < vs.size(); ++i) {
    const auto d = json::hex(vs[i]["data"].str());
    const uint32_t want = static_cast<uint32_t>(vs[i]["crc"].u64());
    CHECK(crc32c(d.data(), d.size()) == want);
    Crc32c inc;
    const size_t cut = d.size() / 3;
    inc.update(d.data(), cut);
    inc.update(d.data() + cut, d.size() - cut);
    CHECK(inc.value() == want);
  }
}

TEST_CASE("SipHash-2-4 reproduces the published reference vectors") {
  const json::Value doc = pt::load("siphash_reference.json");
  const auto key = json::hex(doc["key"].str());
  REQUIRE(key.size() == 16);
  const json::Value& outs = doc["outputs"];
  REQUIRE(outs.size() == 64);
  uint8_t msg[64];
  for (size_t i = 0; i < 64; ++i) msg[i] = static_cast<uint8_t>(i);
  for (size_t n = 0; n < 64; ++n) {
    CAPTURE(n);
    const uint64_t want = std::strtoull(outs[n].str().c_str(), nullptr, 16);
    CHECK(siphash24(key.data(), msg, n) == want);
  }
}

TEST_CASE("COBS matches the cobs package, decodes in place, and rejects malformed input") {
  const json::Value doc = pt::load("cobs_crc.json");
  const json::Value& vs = doc["cobs"];
  REQUIRE(vs.size() > 10);
  for (size_t i = 0; i < vs.size(); ++i) {
    const auto d = json::hex(vs[i]["data"].str());
    const auto e = json::hex(vs[i]["encoded"].str());
    CAPTURE(d.size());
    std::vector<uint8_t> out(cobs_max_encoded(d.size()));
    size_t n = 0;
    REQUIRE(cobs_encode(d.data(), d.size(), out.data(), out.size(), &n) == Status::ok);
    CHECK(pt::hex(out.data(), n) == pt::hex(e));
    if (n > 0) CHECK(cobs_encode(d.data(), d.size(), out.data(), n - 1, &n) == Status::buffer_too_small);
    std::vector<uint8_t> inplace = e;
    size_t m = 0;
    REQUIRE(cobs_decode(inplace.data(), inplace.size(), inplace.data(), inplace.size(), &m) == Status::ok);
    CHECK(pt::hex(inplace.data(), m) == pt::hex(d));
  }
  size_t n = 0;
  uint8_t out[16];
  const uint8_t past_end[] = {0x05, 0x11, 0x22};
  CHECK(cobs_decode(past_end, sizeof past_end, out, sizeof out, &n) == Status::bad_frame);
  const uint8_t zero_inside[] = {0x03, 0x00, 0x22};
  CHECK(cobs_decode(zero_inside, sizeof zero_inside, out, sizeof out, &n) == Status::bad_frame);
  const uint8_t small[] = {0x05, 1, 2, 3, 4};
  CHECK(cobs_decode(small, sizeof small, out, 3, &n) == Status::buffer_too_small);
}

TEST_CASE("serial_encode limits: payload size, capacity, and the largest frame fits kMaxSerialFrame") {
  static uint8_t payload[kMaxSerialPayload + 1];
  static uint8_t out[kMaxSerialFrame + 16];
  for (size_t i = 0; i < sizeof payload; ++i) payload[i] = static_cast<uint8_t>(i | 1);  // no zeros: worst COBS case
  size_t n = 0;
  CHECK(serial_encode(0x42, 1, payload, kMaxSerialPayload + 1, out, sizeof out, &n) == Status::bad_length);
  REQUIRE(serial_encode(0x42, 1, payload, kMaxSerialPayload, out, kMaxSerialFrame, &n) == Status::ok);
  CHECK(n <= kMaxSerialFrame);
  CHECK(out[n - 1] == 0x00);
  for (size_t i = 0; i + 1 < n; ++i) REQUIRE(out[i] != 0x00);
  CHECK(serial_encode(0x42, 1, payload, 10, out, serial_frame_capacity(10) - 1, &n) == Status::buffer_too_small);
  CHECK(serial_encode(0x42, 1, payload, 10, out, serial_frame_capacity(10), &n) == Status::ok);
  // The largest body is accepted by the decoder, one more byte is not (see invalid vectors).
  SerialDecoder dec;
  SerialDecoder::Frame f{};
  REQUIRE(serial_encode(0x42, 9, payload, kMaxSerialPayload, out, sizeof out, &n) == Status::ok);
  Status st = Status::not_found;
  for (size_t i = 0; i < n; ++i) st = dec.push(out[i], &f);
  CHECK(st == Status::ok);
  CHECK(f.len == kMaxSerialPayload);
  CHECK(std::memcmp(f.payload, payload, f.len) == 0);
}

TEST_CASE("serial_encode_msg refuses a message the encoder refuses, writes nothing as success") {
  Telemetry t;
  t.angle.size = kMaxNodes + 1;
  uint8_t out[kMaxSerialFrame];
  size_t n = 77;
  CHECK(serial_encode_msg(t, 1, out, sizeof out, &n) == Status::bad_length);
  CHECK(n == 77);
  RunControl rc;
  rc.op = static_cast<RunOp>(9);
  CHECK(serial_encode_msg(rc, 1, out, sizeof out, &n) == Status::bad_field);
  Hello h;
  CHECK(serial_encode_msg(h, 1, out, 5, &n) == Status::buffer_too_small);
}

TEST_CASE("radio_seal limits and radio_open round trip with a body in place") {
  uint8_t key[16];
  for (int i = 0; i < 16; ++i) key[i] = static_cast<uint8_t>(0xA0 + i);
  RadioHeader h;
  h.version = kRadioVersion;
  h.network_id = 77;
  h.sender = 5;
  h.epoch = 3;
  h.counter = 9;
  uint8_t body[kMaxRadio];
  std::memset(body, 0x33, sizeof body);
  uint8_t out[kMaxRadio + 8];
  size_t n = 0;
  h.kind = RadioKind::heartbeat;
  CHECK(radio_seal(h, body, kMaxRadioBody + 1, key, out, sizeof out, &n) == Status::bad_length);
  REQUIRE(radio_seal(h, body, kMaxRadioBody, key, out, sizeof out, &n) == Status::ok);
  CHECK(n == kMaxRadio);
  CHECK(radio_seal(h, body, 4, key, out, kRadioHeaderSize + 4 + kRadioTagSize - 1, &n) == Status::buffer_too_small);
  h.kind = static_cast<RadioKind>(0);
  CHECK(radio_seal(h, body, 4, key, out, sizeof out, &n) == Status::bad_field);
  RadioHeartbeat hb;
  hb.tick = 1234;
  hb.state = 3;
  REQUIRE(radio_seal_msg(h, hb, key, out, sizeof out, &n) == Status::ok);  // kind comes from the message
  RadioHeader oh;
  const uint8_t* ob = nullptr;
  size_t obl = 0;
  REQUIRE(radio_open(out, n, key, 77, &oh, &ob, &obl) == Status::ok);
  CHECK(oh.kind == RadioKind::heartbeat);
  RadioHeartbeat d;
  REQUIRE(decode(ob, obl, &d) == Status::ok);
  CHECK(d == hb);
  CHECK(radio_open(out, n, key, 78, &oh, &ob, &obl) == Status::wrong_network);
  key[3] ^= 1;
  CHECK(radio_open(out, n, key, 77, &oh, &ob, &obl) == Status::bad_tag);
}

TEST_CASE("ReplayGuard: strictly increasing (epoch, counter); floor after a restart") {
  ReplayGuard g;
  CHECK(g.check(0, 0) == Status::ok);
  g.accept(5, 10);
  CHECK(g.check(5, 10) == Status::replayed);
  CHECK(g.check(5, 9) == Status::replayed);
  CHECK(g.check(4, 0xFFFFFFFFu) == Status::replayed);
  CHECK(g.check(5, 11) == Status::ok);
  CHECK(g.check(6, 0) == Status::ok);
  g.accept(5, 3);  // accept never moves backwards
  CHECK(g.last_epoch() == 5);
  CHECK(g.last_counter() == 10);
  g.reset_floor(6);
  CHECK(g.check(5, 0xFFFFFFFFu) == Status::replayed);
  CHECK(g.check(6, 0) == Status::ok);
  g.accept(6, 0);
  CHECK(g.check(6, 0) == Status::replayed);
}

TEST_CASE("status names and enum helpers come from the schema") {
  CHECK(std::string(status_name(Status::ok)) == "ok");
  CHECK(std::string(status_name(Status::bad_crc)) == "bad_crc");
  CHECK(std::string(status_name(static_cast<Status>(250))) == "unknown");
  CHECK(is_valid(RunOp::arm));
  CHECK_FALSE(is_valid(static_cast<RunOp>(0)));
  CHECK(std::string(to_string(Role::emulator)) == "emulator");
  CHECK(std::string(serial_message_name(Telemetry::kId)) == "telemetry");
  CHECK(serial_message_name(0xEE) == nullptr);
}
