// Fake hardware for core tests: a settable clock, recording PWM, scripted
// encoders, an in-memory store, a byte-pipe serial link and a broadcast
// radio bus that connects any number of endpoints.
#pragma once

#include <doctest/doctest.h>

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <vector>

#include "sg/hal.hpp"
#include "sg/identity.hpp"
#include "sg/radio_frame.hpp"
#include "sg/serial_frame.hpp"

namespace sgtest {

using Bytes = std::vector<uint8_t>;

class FakeClock : public sg::Clock {
 public:
  uint64_t t = 1000000;
  uint64_t now_us() const override { return t; }
};

class FakePwm : public sg::PwmOutput {
 public:
  uint16_t cmp[2] = {0xFFFF, 0xFFFF};
  int writes = 0;
  sg::Status set_comparator(sg::Side side, uint16_t value) override {
    if (value > 2000) return sg::Status::bad_field;
    cmp[static_cast<int>(side)] = value;
    ++writes;
    return sg::Status::ok;
  }
};

class FakeEncoder : public sg::EncoderInput {
 public:
  float angle[2] = {0.0f, 0.0f};
  bool fail[2] = {false, false};
  sg::Status read_angle(sg::Side side, float* a) override {
    if (fail[static_cast<int>(side)]) return sg::Status::io_error;
    *a = angle[static_cast<int>(side)];
    return sg::Status::ok;
  }
};

class FakeStore : public sg::Store {
 public:
  std::map<sg::StoreKey, Bytes> rec;
  bool fail_save = false;
  sg::Status load(sg::StoreKey key, uint8_t* buf, size_t cap, size_t* len) override {
    auto it = rec.find(key);
    if (it == rec.end()) return sg::Status::not_found;
    if (it->second.size() > cap) return sg::Status::buffer_too_small;
    std::copy(it->second.begin(), it->second.end(), buf);
    *len = it->second.size();
    return sg::Status::ok;
  }
  sg::Status save(sg::StoreKey key, const uint8_t* data, size_t len) override {
    if (fail_save) return sg::Status::store_error;
    rec[key] = Bytes(data, data + len);
    return sg::Status::ok;
  }
  uint32_t u32(sg::StoreKey key) {
    uint32_t v = 0;
    REQUIRE(sg::load_u32(*this, key, &v) == sg::Status::ok);
    return v;
  }
};

class FakeSerial : public sg::SerialLink {
 public:
  std::deque<uint8_t> in;
  Bytes out;
  size_t read(uint8_t* buf, size_t cap) override {
    size_t n = 0;
    while (n < cap && !in.empty()) {
      buf[n++] = in.front();
      in.pop_front();
    }
    return n;
  }
  sg::Status write(const uint8_t* data, size_t len) override {
    out.insert(out.end(), data, data + len);
    return sg::Status::ok;
  }
};

/// One shared medium; every endpoint hears every other endpoint's frames.
class RadioBus;

class FakeRadio : public sg::Radio {
 public:
  explicit FakeRadio(RadioBus* bus = nullptr) : bus_(bus) {}
  std::deque<Bytes> inbox;
  std::vector<Bytes> sent;
  bool deaf = false;  ///< drops everything it would receive
  sg::Status send(const uint8_t* frame, size_t len) override;
  sg::Status receive(uint8_t* buf, size_t cap, size_t* len) override {
    if (inbox.empty()) return sg::Status::not_found;
    Bytes f = inbox.front();
    inbox.pop_front();
    if (f.size() > cap) return sg::Status::buffer_too_small;
    std::copy(f.begin(), f.end(), buf);
    *len = f.size();
    return sg::Status::ok;
  }

 private:
  RadioBus* bus_;
};

class RadioBus {
 public:
  std::vector<FakeRadio*> ends;
  FakeRadio& add() {
    owned_.push_back(std::make_unique<FakeRadio>(this));
    ends.push_back(owned_.back().get());
    return *owned_.back();
  }
  void deliver(const FakeRadio* from, const Bytes& f) {
    for (FakeRadio* r : ends)
      if (r != from && !r->deaf) r->inbox.push_back(f);
  }

 private:
  std::vector<std::unique_ptr<FakeRadio>> owned_;
};

inline sg::Status FakeRadio::send(const uint8_t* frame, size_t len) {
  sent.emplace_back(frame, frame + len);
  if (bus_ != nullptr) bus_->deliver(this, sent.back());
  return sg::Status::ok;
}

inline sg::Identity test_identity(uint8_t device_id) {
  sg::Identity id;
  id.device_id = device_id;
  id.network_id = 0x5A17;
  for (int i = 0; i < 16; ++i) id.key[i] = static_cast<uint8_t>(0xA0 + i);
  return id;
}

inline void provision(FakeStore& store, uint8_t device_id) {
  REQUIRE(sg::save_identity(store, test_identity(device_id)) == sg::Status::ok);
}

/// Seals a coordinator frame for module tests.
template <class M>
Bytes seal(const M& m, uint32_t epoch, uint32_t counter, uint8_t sender = 254, const sg::Identity& id = test_identity(0)) {
  sg::proto::RadioHeader h;
  h.version = sg::proto::kRadioVersion;
  h.network_id = id.network_id;
  h.sender = sender;
  h.epoch = epoch;
  h.counter = counter;
  uint8_t buf[256];
  size_t len = 0;
  REQUIRE(sg::radio_seal_msg(h, m, id.key, buf, sizeof buf, &len) == sg::Status::ok);
  return Bytes(buf, buf + len);
}

/// A decoded serial frame the device wrote.
struct OutFrame {
  uint8_t msg_id;
  uint16_t seq;
  Bytes payload;
};

inline std::vector<OutFrame> drain_frames(FakeSerial& s) {
  std::vector<OutFrame> frames;
  sg::SerialDecoder dec;
  for (uint8_t b : s.out) {
    sg::SerialDecoder::Frame f{};
    const sg::Status st = dec.push(b, &f);
    if (st == sg::Status::ok) frames.push_back({f.msg_id, f.seq, Bytes(f.payload, f.payload + f.len)});
    REQUIRE((st == sg::Status::ok || st == sg::Status::not_found));
  }
  s.out.clear();
  return frames;
}

template <class M>
void send_request(FakeSerial& s, const M& m, uint16_t seq) {
  uint8_t buf[sg::kMaxSerialFrame];
  size_t len = 0;
  REQUIRE(sg::serial_encode_msg(m, seq, buf, sizeof buf, &len) == sg::Status::ok);
  s.in.insert(s.in.end(), buf, buf + len);
}

}  // namespace sgtest
