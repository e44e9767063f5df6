// A coordinator and N real modules on the emulator's radio channel (with no
// latency, so a frame sent in one step is heard in the next) and devices: one
// world clock, ideal legs (angle speed proportional to the comparator: enough
// for the reports to move; check 4 uses the emulator's whole world instead),
// PWMs that count refused values and stores that can lose power in the middle
// of a write.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "test_kit.hpp"
#include "rel_campaign.hpp"
#include "sg/coordinator.hpp"
#include "sg/crc32c.hpp"
#include "sg/module.hpp"
#include "sg/sim/radio_channel.hpp"
#include "table_builder.hpp"

namespace rel {

namespace proto = sg::proto;
using sg::Status;
using sgtest::Bytes;
using sg::sim::Direction;
using sg::sim::RadioFrame;
using sg::sim::RadioParams;

/// The channel the checks start from: lossless and instant; each check adds its impairments.
inline RadioParams clean_channel() {
  RadioParams p;
  p.loss = 0.0;
  p.latency_us = 0;
  p.jitter_us = 0;
  p.inbox_frames = 128;
  return p;
}

using sg::sim::PowerCutPlan;
using sg::sim::SimPwm;
using sg::sim::SimStore;
using sgtest::Legs;

struct RigOptions {
  size_t modules = 9;
  uint64_t seed = 1;
  uint32_t tick_us = 75000;
  uint32_t first_counter = 0;
  double ideal_hz = 4.0;  ///< leg revolutions per second at cmp = TOP
  bool telemetry = true;
};

inline Bytes complete_two_subgraph_table(size_t modules, float k, uint16_t base, uint32_t tick_us) {
  std::vector<uint16_t> bases(2 * modules, base);
  std::vector<sgtest::TestEdge> edges;
  const float w = k / static_cast<float>(modules);
  for (size_t side = 0; side < 2; ++side)
    for (size_t a = 0; a < modules; ++a)
      for (size_t b = 0; b < modules; ++b)
        if (a != b) edges.push_back({static_cast<uint8_t>(2 * a + side), static_cast<uint8_t>(2 * b + side), w});
  return sgtest::make_table(static_cast<uint8_t>(modules), tick_us, bases, edges);
}

class Rig {
 public:
  struct Mod {
    explicit Mod(double ideal_hz) : enc(ideal_hz) {}
    SimPwm pwm;
    Legs enc;
    std::unique_ptr<SimStore> store;
    std::unique_ptr<sg::Module> m;
  };

  explicit Rig(const RigOptions& o, PowerCutPlan* saves = nullptr)
      : opt(o), now_us(1000000 + (o.seed * 7919) % 50000),  // random phase between runs
        bus(o.modules, clean_channel(), o.seed, &now_us), cstore(saves, -1), saves_(saves) {
    const uint64_t cut_at = saves_ != nullptr ? saves_->cut_at : 0;
    if (saves_ != nullptr) saves_->cut_at = UINT64_MAX;  // provisioning is not part of the sweep
    REQUIRE(sg::save_identity(cstore, sgtest::test_identity(0)) == Status::ok);
    for (size_t i = 0; i < o.modules; ++i) {
      auto md = std::make_unique<Mod>(o.ideal_hz);
      md->store = std::make_unique<SimStore>(saves, static_cast<int>(i));
      REQUIRE(sg::save_identity(*md->store, sgtest::test_identity(static_cast<uint8_t>(i))) == Status::ok);
      Rng r(o.seed * 31 + i);
      md->enc.set(sg::Side::left, r.uniform() * 6.283185307179586);
      md->enc.set(sg::Side::right, r.uniform() * 6.283185307179586);
      mods.push_back(std::move(md));
    }
    if (saves_ != nullptr) {
      saves_->saves = 0;
      saves_->cut_at = cut_at;
    }
    (void)boot_coordinator();
    reboot_cut_devices();
    for (size_t i = 0; i < o.modules; ++i) {
      (void)boot_module(i);
      reboot_cut_devices();
    }
  }

  sg::CoordinatorConfig coordinator_config() const {
    sg::CoordinatorConfig c;
    c.tick_period_us = opt.tick_us;
    c.first_counter = opt.first_counter;
    c.telemetry = opt.telemetry;
    return c;
  }
  sg::ModuleConfig module_config() const {
    sg::ModuleConfig c;
    c.default_period_us = opt.tick_us;
    c.first_counter = opt.first_counter;
    return c;
  }

  Status boot_coordinator() {
    coord.reset();
    bus.clear_inbox(0);
    bus.set_silent(0, false);
    cstore.set_powered(true);
    decoder_.reset();
    coord = std::make_unique<sg::Coordinator>(coordinator_config(), clock, bus.coordinator(), serial, cstore);
    const Status s = coord->begin();
    ++coordinator_boots;
    return s;
  }
  Status boot_module(size_t i) {
    Mod& md = *mods[i];
    md.m.reset();
    bus.clear_inbox(static_cast<uint32_t>(i + 1));
    bus.set_silent(static_cast<uint32_t>(i + 1), false);
    md.store->set_powered(true);
    md.m = std::make_unique<sg::Module>(module_config(), clock, md.pwm, md.enc, bus.module(i), *md.store);
    return md.m->begin();
  }

  /// Reboots whichever device lost power in a save during the last call.
  void reboot_cut_devices() {
    if (saves_ == nullptr || saves_->cut_device == PowerCutPlan::kNoDevice) return;
    const int d = saves_->cut_device;
    saves_->cut_device = PowerCutPlan::kNoDevice;
    saves_->cut_at = UINT64_MAX;  // one power cut per run
    if (d == -1) {
      (void)boot_coordinator();
    } else {
      (void)boot_module(static_cast<size_t>(d));
    }
  }
  void mark_dead_if_cut() {
    if (saves_ != nullptr && saves_->cut_device != PowerCutPlan::kNoDevice) bus.set_silent(saves_->cut_device == -1 ? 0u : static_cast<uint32_t>(saves_->cut_device + 1), true);
  }

  /// Advances device time, running every device the way the emulator does.
  void run_us(uint64_t us, uint32_t step_us = 1000) {
    const double dt = step_us * 1e-6;
    for (uint64_t t = 0; t < us; t += step_us) {
      now_us += step_us;
      for (auto& md : mods) md->enc.turn(md->pwm, dt);
      bus.deliver_due();
      for (size_t i = 0; i < mods.size(); ++i) {
        mods[i]->m->poll();
        mark_dead_if_cut();
        mods[i]->m->update();
        mark_dead_if_cut();
        reboot_cut_devices();
      }
      bus.deliver_due();  // the reports sent in this step reach the coordinator in this step
      coord->poll();
      mark_dead_if_cut();
      if (now_us >= coord->next_tick_us()) {
        coord->tick();
        mark_dead_if_cut();
        ++ticks_run;
        if (on_tick) on_tick();
      }
      reboot_cut_devices();
      if (on_step) on_step();
    }
  }

  // ---- serial requests
  template <class M>
  void send(const M& m) {
    sgtest::send_request(serial, m, seq++);
  }
  /// Sends a request, polls, and returns the status of its reply (ok for ack or a reply message).
  template <class M>
  Status request(const M& m) {
    const uint16_t s = seq;
    serial.out.clear();
    send(m);
    do coord->poll();  // one poll() reads a bounded number of bytes
    while (!serial.in.empty());
    Status result = Status::timeout;
    for (const sgtest::OutFrame& f : sgtest::drain_frames(serial)) {
      if (f.seq != s || f.msg_id == proto::Telemetry::kId || f.msg_id == proto::Log::kId ||
          f.msg_id == proto::LearnerEvent::kId)
        continue;
      if (f.msg_id == proto::Nack::kId) {
        proto::Nack n;
        REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &n) == Status::ok);
        result = n.status;
      } else {
        result = Status::ok;
      }
    }
    return result;
  }
  Status push_table(const Bytes& blob) {
    proto::TableBegin b;
    b.total_len = static_cast<uint32_t>(blob.size());
    b.hash = sg::crc32c(blob.data(), blob.size());
    Status s = request(b);
    if (s != Status::ok) return s;
    for (size_t off = 0; off < blob.size(); off += proto::kMaxChunk) {
      proto::TableChunk c;
      c.offset = static_cast<uint32_t>(off);
      const size_t n = std::min<size_t>(proto::kMaxChunk, blob.size() - off);
      c.data.size = static_cast<uint16_t>(n);
      std::copy(blob.begin() + off, blob.begin() + off + n, c.data.data);
      s = request(c);
      if (s != Status::ok) return s;
    }
    proto::TableCommit cm;
    cm.hash = b.hash;
    return request(cm);
  }
  Status run_op(proto::RunOp op) {
    proto::RunControl rc;
    rc.op = op;
    return request(rc);
  }
  /// Pushes the two-subgraph table, starts, and runs until every module is armed.
  void start_default(float k = 300.0f, uint16_t base = 1000) {
    REQUIRE(push_table(complete_two_subgraph_table(opt.modules, k, base, opt.tick_us)) == Status::ok);
    REQUIRE(run_op(proto::RunOp::start) == Status::ok);
  }
  bool all_armed() const {
    for (auto& md : mods)
      if (!md->m->armed()) return false;
    return true;
  }

  RigOptions opt;
  uint64_t now_us;
  sg::sim::SimClock clock{&now_us, 0, 0};
  sg::sim::RadioChannel bus;
  sgtest::MemorySerial serial;
  SimStore cstore;
  std::unique_ptr<sg::Coordinator> coord;
  std::vector<std::unique_ptr<Mod>> mods;
  uint16_t seq = 1;
  uint64_t ticks_run = 0;
  int coordinator_boots = 0;
  std::function<void()> on_tick;
  std::function<void()> on_step;

 private:
  PowerCutPlan* saves_;
  sg::SerialDecoder decoder_;
};

/// Reads the radio header of a frame (no verification): for bookkeeping in tests.
inline proto::RadioHeader peek_header(const uint8_t* f, size_t len) {
  proto::RadioHeader h{};
  if (len >= proto::kRadioHeaderSize) (void)proto::decode(f, proto::kRadioHeaderSize, &h);
  return h;
}

}  // namespace rel
