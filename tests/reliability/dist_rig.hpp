// The emulator's world (calibrated DC-motor legs, encoders, its default
// quiet-room radio, clocks with random power-on offsets) running a 9-module
// collective in centralized or distributed mode, driven through the
// coordinator's serial link as a host would.
#pragma once

#include <cmath>
#include <complex>
#include <memory>

#include "rel_rig.hpp"
#include "sg/sim/world.hpp"

namespace rel {

inline constexpr size_t kDistModules = 9;
inline constexpr float kDistK = 300.0f;  // coupling k (weights k/N), as the emulator sync tests

struct DistRun {
  sgtest::MemorySerial serial;
  std::unique_ptr<sg::sim::World> world;
  uint16_t seq = 1;

  explicit DistRun(uint64_t seed) {
    sg::sim::WorldOptions o;
    o.modules = kDistModules;
    o.seed = seed;
    world = std::make_unique<sg::sim::World>(o, serial, nullptr);
    REQUIRE(world->begin() == Status::ok);
  }
  sg::Coordinator& coord() { return world->coordinator(); }
  /// Sends a request; returns the status of its reply.
  template <class M>
  Status request(const M& m) {
    serial.out.clear();
    const uint16_t s = seq++;
    sgtest::send_request(serial, m, s);
    world->idle_poll();
    for (const auto& f : sgtest::drain_frames(serial)) {
      if (f.seq != s || f.msg_id == proto::Telemetry::kId || f.msg_id == proto::Log::kId) continue;
      if (f.msg_id == proto::Ack::kId) return Status::ok;
      proto::Nack n;
      REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &n) == Status::ok);
      return n.status;
    }
    return Status::timeout;
  }
  void push_and_start(bool distributed, float k = kDistK) {
    push(k);
    REQUIRE(request(proto::RunControl{proto::RunOp::start}) == Status::ok);
    if (distributed) REQUIRE(request(proto::RunControl{proto::RunOp::distributed}) == Status::ok);
  }
  /// Pushes the two-subgraph table with coupling k; returns its hash.
  uint32_t push(float k) {
    const Bytes blob = complete_two_subgraph_table(kDistModules, k, 1000, 75000);
    REQUIRE(sgtest::upload_table(blob, [this](const auto& m) { return request(m); }) == Status::ok);
    return sg::crc32c(blob.data(), blob.size());
  }
  /// Runs until the coordinator runs the table with this hash (at most limit_s); false if it never did.
  bool run_until_table(uint32_t hash, double limit_s) {
    const uint64_t start = world->now_us();
    while (coord().table_hash() != hash) {
      if (world->now_us() - start > static_cast<uint64_t>(limit_s * 1e6)) return false;
      world->step();
      if (serial.out.size() > 1000000) serial.out.clear();
    }
    return true;
  }
  void run_s(double s) {
    const uint64_t until = world->now_us() + static_cast<uint64_t>(s * 1e6);
    while (world->now_us() < until) {
      world->step();
      if (serial.out.size() > 1000000) serial.out.clear();  // telemetry is not read here
    }
  }
  /// Order parameter of one side from the legs' true angles (the plant).
  double r_side(int side, int skip_module = -1) const {
    std::complex<double> z = 0;
    int n = 0;
    for (size_t m = 0; m < kDistModules; ++m) {
      if (static_cast<int>(m) == skip_module) continue;
      z += std::polar(1.0, world->leg(2 * m + side).angle_rad());
      ++n;
    }
    return std::abs(z) / n;
  }
  double r_min() const { return std::min(r_side(0), r_side(1)); }
  /// Runs up to limit_s; the first time both sides exceed threshold (-1: never).
  double time_to_sync(double threshold, double limit_s) {
    const uint64_t start = world->now_us();
    while (world->now_us() - start < static_cast<uint64_t>(limit_s * 1e6)) {
      run_s(0.075);
      if (r_min() > threshold) return static_cast<double>(world->now_us() - start) * 1e-6;
    }
    return -1;
  }
  /// Mean and minimum of min(r_left, r_right) sampled every 75 ms for s seconds.
  std::pair<double, double> steady_r(double s) {
    double sum = 0, lo = 1;
    int n = 0;
    const uint64_t start = world->now_us();
    while (world->now_us() - start < static_cast<uint64_t>(s * 1e6)) {
      run_s(0.075);
      const double r = r_min();
      sum += r;
      lo = std::min(lo, r);
      ++n;
    }
    return {n > 0 ? sum / n : 0, lo};
  }
  /// Legs moving: every leg's comparator above 0.
  size_t modules_driving() {
    size_t k = 0;
    for (size_t m = 0; m < kDistModules; ++m) {
      if (world->pwm(m).comparator(sg::Side::left) > 0 && world->pwm(m).comparator(sg::Side::right) > 0) ++k;
    }
    return k;
  }
};

}  // namespace rel
