// What the core tests put around one device: the emulator's own devices
// (sg::sim: PWM, store, clock, memory serial, radio channel, legs and
// encoders), a few compositions of them that let a test play the rest of the
// collective, and helpers to seal radio frames and speak the serial protocol.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "sg/crc32c.hpp"
#include "sg/hal.hpp"
#include "sg/identity.hpp"
#include "sg/radio_frame.hpp"
#include "sg/serial_frame.hpp"
#include "sg/sim/encoder.hpp"
#include "sg/sim/leg_plant.hpp"
#include "sg/sim/radio_channel.hpp"
#include "sg/sim/sim_devices.hpp"
#include "sg/sim/world.hpp"

namespace sgtest {

using Bytes = std::vector<uint8_t>;
using sg::sim::MemorySerial;
using sg::sim::SimClock;
using sg::sim::SimPwm;
using sg::sim::SimStore;

/// A module's two legs as ideal plants read through the emulator's exact
/// encoder: a test places the angles, or lets the legs turn with the PWM.
struct Legs {
  explicit Legs(double ideal_hz = 0.0)
      : plant{sg::sim::LegPlant::ideal(ideal_hz), sg::sim::LegPlant::ideal(ideal_hz)},
        input(&plant[0], &plant[1], sg::sim::EncoderSpec{sg::sim::EncoderKind::ideal, 0, 0.0}, 1, 0) {}
  Legs(const Legs&) = delete;
  Legs& operator=(const Legs&) = delete;
  operator sg::EncoderInput&() { return input; }
  void set(sg::Side side, double angle_rad) { plant[side == sg::Side::left ? 0 : 1].set_angle_rad(angle_rad); }
  double angle(sg::Side side) const { return plant[side == sg::Side::left ? 0 : 1].angle_rad(); }
  /// The sensor of one leg stops answering.
  void fail(sg::Side side) { input.leg(side).set_fault(sg::sim::EncoderFault::off); }
  /// Both legs turn for dt_s at the duty the PWM holds.
  void turn(const SimPwm& pwm, double dt_s) {
    plant[0].step(dt_s, pwm.duty(sg::Side::left));
    plant[1].step(dt_s, pwm.duty(sg::Side::right));
  }

  sg::sim::LegPlant plant[2];
  sg::sim::SimEncoderInput input;
};

/// One device alone on an ideal radio channel: the test plays every other
/// device, putting frames into its inbox (hear) and reading what it sent.
class Alone final : public sg::sim::RadioObserver {
 public:
  enum class As : uint8_t { coordinator, module };
  explicit Alone(As as = As::module) : channel_(1, ideal(), 1, &time_), endpoint_(as == As::module ? 1u : 0u) {
    channel_.observer = this;
    channel_.set_silent(1 - endpoint_, true);  // nobody else listens or talks
  }
  Alone(const Alone&) = delete;
  Alone& operator=(const Alone&) = delete;
  operator sg::Radio&() { return endpoint_ == 0 ? channel_.coordinator() : channel_.module(0); }
  void hear(const Bytes& f) { channel_.inject(endpoint_, f.data(), f.size()); }
  void on_send(uint32_t endpoint, const uint8_t* frame, size_t len) override {
    if (endpoint == endpoint_) sent.emplace_back(frame, frame + len);
  }
  std::vector<Bytes> sent;

 private:
  static sg::sim::RadioParams ideal() {
    sg::sim::RadioParams p;
    p.ideal = true;
    return p;
  }
  uint64_t time_ = 0;  // an ideal channel never waits
  sg::sim::RadioChannel channel_;
  uint32_t endpoint_;
};

/// One module's devices, the module alone on an ideal channel: the test plays
/// the coordinator. All device clocks show one time, `now_us`.
struct LoneModule {
  uint64_t now_us = 1000000;
  SimClock clock{&now_us, 0, 0};
  SimPwm pwm;
  Legs enc;
  Alone radio{Alone::As::module};
  SimStore store;
};

/// A coordinator's devices, the coordinator alone on an ideal channel: the
/// test plays the host and the modules.
struct LoneCoordinator {
  uint64_t now_us = 1000000;
  SimClock clock{&now_us, 0, 0};
  MemorySerial serial;
  SimStore store;
  Alone radio{Alone::As::coordinator};
};

/// Counts the frames one endpoint of a channel sent.
class SendCounter final : public sg::sim::RadioObserver {
 public:
  explicit SendCounter(uint32_t endpoint) : endpoint_(endpoint) {}
  void on_send(uint32_t endpoint, const uint8_t*, size_t) override { sent += endpoint == endpoint_ ? 1 : 0; }
  uint64_t sent = 0;

 private:
  uint32_t endpoint_;
};

inline uint32_t stored_u32(sg::Store& store, sg::StoreKey key) {
  uint32_t v = 0;
  REQUIRE(sg::load_u32(store, key, &v) == sg::Status::ok);
  return v;
}

/// The raw bytes of the record under `key`, whatever they hold (a test of a
/// corrupt record needs to see that nothing rewrote it); false if there is none.
inline bool load_record(sg::Store& store, sg::StoreKey key, Bytes* out) {
  Bytes buf(sg::kMaxStoreRecordBytes);
  size_t len = 0;
  const sg::Status st = store.load(key, buf.data(), buf.size(), &len);
  if (st == sg::Status::not_found) return false;
  REQUIRE(st == sg::Status::ok);
  buf.resize(len);
  *out = buf;
  return true;
}

inline bool has_record(sg::Store& store, sg::StoreKey key) {
  Bytes ignored;
  return load_record(store, key, &ignored);
}

/// Writes raw bytes as a record (a corrupt record for boot tests).
inline void put_record(sg::Store& store, sg::StoreKey key, const Bytes& data) {
  REQUIRE(store.save(key, data.data(), data.size()) == sg::Status::ok);
}

inline sg::Identity test_identity(uint8_t device_id) {
  sg::Identity id;
  id.device_id = device_id;
  id.network_id = 0x5A17;
  for (int i = 0; i < 16; ++i) id.key[i] = static_cast<uint8_t>(0xA0 + i);
  return id;
}

inline void provision(sg::Store& store, uint8_t device_id) {
  REQUIRE(sg::save_identity(store, test_identity(device_id)) == sg::Status::ok);
}

/// The emulator's world as the rig of these tests: an instant, lossless
/// channel, motionless ideal legs at angle 0, one clock for every device, the
/// firmware's default configs and no sim hooks (as on hardware).
inline sg::sim::WorldOptions rig_options(int n_modules, bool provisioned = true) {
  sg::sim::WorldOptions o;
  o.modules = static_cast<size_t>(n_modules);
  o.plant = sg::sim::PlantKind::ideal;
  o.ideal_hz = 0.0;
  o.random_initial_angles = false;
  o.radio.loss = 0.0;
  o.radio.latency_us = 0;
  o.radio.jitter_us = 0;
  o.radio.inbox_frames = 128;
  o.coordinator_config = sg::CoordinatorConfig{};
  o.module_config = sg::ModuleConfig{};
  o.identity = test_identity(0);
  o.provision_coordinator = provisioned;
  o.sim_hooks = false;
  o.device_time_is_world_time = true;
  o.start_us = 1000000;
  return o;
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

inline std::vector<OutFrame> drain_frames(MemorySerial& s) {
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
void send_request(MemorySerial& s, const M& m, uint16_t seq) {
  uint8_t buf[sg::kMaxSerialFrame];
  size_t len = 0;
  REQUIRE(sg::serial_encode_msg(m, seq, buf, sizeof buf, &len) == sg::Status::ok);
  s.in.insert(s.in.end(), buf, buf + len);
}

/// Uploads a table the way the host does: table_begin, table_chunks of at
/// most kMaxChunk bytes, table_commit. `send(message)` carries each request
/// and returns its status; the upload stops at the first that is not ok.
template <class Send>
sg::Status upload_table(const Bytes& blob, Send&& send) {
  sg::proto::TableBegin b;
  b.total_len = static_cast<uint32_t>(blob.size());
  b.hash = sg::crc32c(blob.data(), blob.size());
  sg::Status st = send(b);
  for (size_t off = 0; st == sg::Status::ok && off < blob.size(); off += sg::proto::kMaxChunk) {
    sg::proto::TableChunk c;
    c.offset = static_cast<uint32_t>(off);
    const size_t n = std::min<size_t>(sg::proto::kMaxChunk, blob.size() - off);
    c.data.size = static_cast<uint16_t>(n);
    std::copy(blob.begin() + static_cast<std::ptrdiff_t>(off), blob.begin() + static_cast<std::ptrdiff_t>(off + n),
              c.data.data);
    st = send(c);
  }
  if (st != sg::Status::ok) return st;
  sg::proto::TableCommit cm;
  cm.hash = b.hash;
  return send(cm);
}

}  // namespace sgtest
