// The reliability tests' view of the emulator's World: a coordinator and N
// real modules on the emulator's radio channel (lossless and without latency
// until a test adds impairments) and devices: one clock for every device,
// ideal legs (angle speed proportional to the comparator: enough for the
// reports to move; the synchronisation test uses the realistic plant), PWMs
// that count refused values and stores that can lose power in the middle of a
// write. The firmware runs without sim hooks, as on hardware.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rel_campaign.hpp"
#include "sg/coordinator.hpp"
#include "sg/crc32c.hpp"
#include "sg/module.hpp"
#include "sg/sim/radio_channel.hpp"
#include "sg/sim/world.hpp"
#include "table_builder.hpp"
#include "test_kit.hpp"

namespace rel {

namespace proto = sg::proto;
using sg::Status;
using sg::sim::Direction;
using sg::sim::PowerCutPlan;
using sg::sim::RadioFrame;
using sg::sim::RadioParams;
using sg::sim::SimPwm;
using sg::sim::SimStore;
using sgtest::Bytes;

/// The channel the checks start from: lossless and instant; each check adds its impairments.
inline RadioParams clean_channel() {
  RadioParams p;
  p.loss = 0.0;
  p.latency_us = 0;
  p.jitter_us = 0;
  p.inbox_frames = 128;
  return p;
}

struct RigOptions {
  size_t modules = 9;
  uint64_t seed = 1;
  uint32_t tick_us = 75000;
  uint32_t first_counter = 0;         ///< coordinator's (and the modules' unless set below)
  std::optional<uint32_t> module_first_counter;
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

inline sg::sim::WorldOptions rig_world_options(const RigOptions& o, PowerCutPlan* saves) {
  sg::sim::WorldOptions w;
  w.modules = o.modules;
  w.seed = o.seed;
  w.plant = sg::sim::PlantKind::ideal;
  w.ideal_hz = o.ideal_hz;
  w.radio = clean_channel();
  w.tick_us = o.tick_us;
  sg::CoordinatorConfig c;
  c.tick_period_us = o.tick_us;
  c.first_counter = o.first_counter;
  c.telemetry = o.telemetry;
  w.coordinator_config = c;
  sg::ModuleConfig m;
  m.default_period_us = o.tick_us;
  m.first_counter = o.module_first_counter.value_or(o.first_counter);
  w.module_config = m;
  w.identity = sgtest::test_identity(0);
  w.sim_hooks = false;
  w.device_time_is_world_time = true;
  w.start_us = 1000000 + (o.seed * 7919) % 50000;  // random phase between runs
  w.power_cuts = saves;
  return w;
}

class Rig {
 public:
  /// With `saves`, every store of the rig shares that power-cut plan.
  explicit Rig(const RigOptions& o, PowerCutPlan* saves = nullptr)
      : opt(o), world(rig_world_options(o, saves), serial, nullptr) {
    REQUIRE(world.begin() == Status::ok);
  }

  sg::Coordinator& coord() { return world.coordinator(); }
  sg::Module& module(size_t m) { return world.module(m); }
  const SimPwm& pwm(size_t m) { return world.pwm(m); }
  size_t modules() const { return world.modules(); }
  sg::sim::RadioChannel& bus() { return world.radio(); }
  uint64_t now_us() const { return world.now_us(); }
  uint64_t ticks_run() const { return world.ticks_run(); }
  uint32_t coordinator_boots() const { return world.coordinator_boots(); }

  Status boot_coordinator() { return world.power_on_coordinator(); }
  Status boot_module(size_t i) { return world.power_on_module(i); }
  /// Powers on whichever device lost power in a save during the last direct call.
  void reboot_cut_devices() { world.restart_cut_device(); }

  /// Advances world time in steps of step_us (and to every tick instant).
  void run_us(uint64_t us, uint32_t step_us = 1000) {
    world.set_physics_step_us(step_us);
    const uint64_t until = world.now_us() + us;
    while (world.now_us() < until) {
      world.step();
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
    do coord().poll();  // one poll() reads a bounded number of bytes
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
    return sgtest::upload_table(blob, [this](const auto& m) { return request(m); });
  }
  Status run_op(proto::RunOp op) {
    proto::RunControl rc;
    rc.op = op;
    return request(rc);
  }
  /// The host's re-arm policy (RAM only on the coordinator: set it again after its reboot).
  Status set_rearm_policy(uint32_t max_failsafe_ms) {
    proto::RearmPolicy p;
    p.max_failsafe_ms = max_failsafe_ms;
    return request(p);
  }
  /// Pushes the two-subgraph table, starts, and runs until every module is armed.
  void start_default(float k = 300.0f, uint16_t base = 1000) {
    REQUIRE(push_table(complete_two_subgraph_table(opt.modules, k, base, opt.tick_us)) == Status::ok);
    REQUIRE(run_op(proto::RunOp::start) == Status::ok);
  }
  bool all_armed() {
    for (size_t m = 0; m < modules(); ++m)
      if (!module(m).armed()) return false;
    return true;
  }

  RigOptions opt;
  sgtest::MemorySerial serial;
  sg::sim::World world;
  uint16_t seq = 1;
  /// Called after every step run_us takes.
  std::function<void()> on_step;
};

/// Reads the radio header of a frame (no verification): for bookkeeping in tests.
inline proto::RadioHeader peek_header(const uint8_t* f, size_t len) {
  proto::RadioHeader h{};
  if (len >= proto::kRadioHeaderSize) (void)proto::decode(f, proto::kRadioHeaderSize, &h);
  return h;
}

}  // namespace rel
