// Every vector the Python codec wrote must be reproduced byte for byte by the
// C++ codec, and every invalid vector must be rejected with its stated status.
#include <doctest/doctest.h>

#include <map>
#include <type_traits>

#include "common.hpp"
#include "sg/radio_frame.hpp"
#include "sg/serial_frame.hpp"
#include "vector_fields.gen.hpp"

using namespace sg;
using namespace sg::proto;

TEST_CASE("serial vectors: encode(fields) == bytes, decode(bytes) == fields") {
  const json::Value doc = pt::load("serial.json");
  const json::Value& vs = doc["vectors"];
  REQUIRE(vs.size() > 0);
  std::map<std::string, int> seen;
  for (size_t i = 0; i < vs.size(); ++i) {
    const json::Value& v = vs[i];
    const std::string name = v["message"].str();
    CAPTURE(name);
    CAPTURE(v["variant"].str());
    const auto payload = json::hex(v["payload"].str());
    const auto frame = json::hex(v["frame"].str());
    const uint16_t seq = static_cast<uint16_t>(v["seq"].u64());
    const bool known = vf::visit_serial_by_name(name, [&](auto* tag) {
      using M = std::remove_pointer_t<decltype(tag)>;
      M m;
      vf::from_json(v["fields"], &m);
      uint8_t buf[kMaxSerialFrame];
      size_t n = 0;
      REQUIRE(encode(m, buf, sizeof buf, &n) == Status::ok);
      CHECK(pt::hex(buf, n) == pt::hex(payload));
      REQUIRE(serial_encode_msg(m, seq, buf, sizeof buf, &n) == Status::ok);
      CHECK(pt::hex(buf, n) == pt::hex(frame));
      // Decode the frame byte by byte, then the payload.
      SerialDecoder dec;
      SerialDecoder::Frame f{};
      Status last = Status::not_found;
      for (size_t k = 0; k < frame.size(); ++k) {
        last = dec.push(frame[k], &f);
        if (k + 1 < frame.size()) REQUIRE(last == Status::not_found);
      }
      REQUIRE(last == Status::ok);
      CHECK(f.msg_id == M::kId);
      CHECK(f.seq == seq);
      M d;
      REQUIRE(decode(f.payload, f.len, &d) == Status::ok);
      CHECK(d == m);
      CHECK(check_serial(f.msg_id, f.payload, f.len) == Status::ok);
    });
    REQUIRE(known);
    seen[name]++;
  }
  // At least one vector for every serial message of the schema.
  for (int id = 0; id < 256; ++id) {
    const char* n = serial_message_name(static_cast<uint8_t>(id));
    if (n) CHECK_MESSAGE(seen[n] > 0, n);
  }
}

TEST_CASE("radio vectors: seal(header, fields, key) == frame, open(frame) == header and fields") {
  const json::Value doc = pt::load("radio.json");
  const json::Value& vs = doc["vectors"];
  std::map<std::string, int> seen;
  for (size_t i = 0; i < vs.size(); ++i) {
    const json::Value& v = vs[i];
    const std::string name = v["message"].str();
    CAPTURE(name);
    const auto key = json::hex(v["key"].str());
    const auto body = json::hex(v["body"].str());
    const auto frame = json::hex(v["frame"].str());
    RadioHeader h;
    vf::from_json(v["header"], &h);
    REQUIRE(vf::visit_radio_by_name(name, [&](auto* tag) {
      using M = std::remove_pointer_t<decltype(tag)>;
      M m;
      vf::from_json(v["fields"], &m);
      uint8_t buf[kMaxRadio];
      size_t n = 0;
      REQUIRE(encode(m, buf, sizeof buf, &n) == Status::ok);
      CHECK(pt::hex(buf, n) == pt::hex(body));
      REQUIRE(radio_seal_msg(h, m, key.data(), buf, sizeof buf, &n) == Status::ok);
      CHECK(pt::hex(buf, n) == pt::hex(frame));
      RadioHeader oh;
      const uint8_t* ob = nullptr;
      size_t obl = 0;
      REQUIRE(radio_open(frame.data(), frame.size(), key.data(), h.network_id, &oh, &ob, &obl) == Status::ok);
      CHECK(oh == h);
      M d;
      REQUIRE(decode(ob, obl, &d) == Status::ok);
      CHECK(d == m);
      CHECK(check_radio(static_cast<uint8_t>(oh.kind), ob, obl) == Status::ok);
    }));
    seen[name]++;
  }
  for (int k = 0; k < 256; ++k) {
    const char* n = radio_message_name(static_cast<uint8_t>(k));
    if (n) CHECK_MESSAGE(seen[n] > 0, n);
  }
}

TEST_CASE("invalid serial streams give the stated statuses") {
  const json::Value doc = pt::load("invalid_serial.json");
  const json::Value& vs = doc["vectors"];
  REQUIRE(vs.size() >= 10);
  for (size_t i = 0; i < vs.size(); ++i) {
    const json::Value& v = vs[i];
    CAPTURE(v["name"].str());
    const auto stream = json::hex(v["stream"].str());
    std::vector<std::string> got;
    SerialDecoder dec;
    for (uint8_t b : stream) {
      SerialDecoder::Frame f{};
      const Status st = dec.push(b, &f);
      if (st == Status::not_found) continue;
      got.push_back(status_name(st == Status::ok ? check_serial(f.msg_id, f.payload, f.len) : st));
    }
    std::vector<std::string> want;
    for (size_t k = 0; k < v["results"].size(); ++k) want.push_back(v["results"][k].str());
    CHECK(got == want);
  }
}

TEST_CASE("invalid radio frames give the stated statuses, with a per-sender replay guard") {
  const json::Value doc = pt::load("invalid_radio.json");
  const auto key = json::hex(doc["key"].str());
  const uint16_t net = static_cast<uint16_t>(doc["network_id"].u64());
  const json::Value& vs = doc["vectors"];
  REQUIRE(vs.size() >= 8);
  for (size_t i = 0; i < vs.size(); ++i) {
    const json::Value& v = vs[i];
    CAPTURE(v["name"].str());
    std::map<uint8_t, ReplayGuard> guards;
    std::vector<std::string> got, want;
    for (size_t k = 0; k < v["frames"].size(); ++k) {
      const auto frame = json::hex(v["frames"][k].str());
      RadioHeader h;
      h.sender = 0xAA;  // must stay untouched on failure
      const uint8_t* body = nullptr;
      size_t body_len = 12345;
      Status st = radio_open(frame.data(), frame.size(), key.data(), net, &h, &body, &body_len);
      if (st != Status::ok) {
        CHECK(h.sender == 0xAA);
        CHECK(body == nullptr);
        CHECK(body_len == 12345);
      } else {
        st = check_radio(static_cast<uint8_t>(h.kind), body, body_len);
      }
      if (st == Status::ok) {
        ReplayGuard& g = guards[h.sender];
        st = g.check(h.epoch, h.counter);
        if (st == Status::ok) g.accept(h.epoch, h.counter);
      }
      got.push_back(status_name(st));
      want.push_back(v["results"][k].str());
    }
    CHECK(got == want);
  }
}

TEST_CASE("invalid payloads give the stated status") {
  const json::Value doc = pt::load("invalid_payload.json");
  const json::Value& vs = doc["vectors"];
  REQUIRE(vs.size() > 20);
  for (size_t i = 0; i < vs.size(); ++i) {
    const json::Value& v = vs[i];
    CAPTURE(v["message"].str());
    CAPTURE(v["name"].str());
    const auto p = json::hex(v["payload"].str());
    const uint8_t id = static_cast<uint8_t>(v["id"].u64());
    const Status st = v["link"].str() == "serial" ? check_serial(id, p.data(), p.size()) : check_radio(id, p.data(), p.size());
    CHECK(std::string(status_name(st)) == v["status"].str());
  }
}
