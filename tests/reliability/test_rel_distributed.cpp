// Distributed mode on the emulator's world: the collective synchronises with
// every module computing its own legs, keeps doing so when the coordinator
// is killed (where centralized mode fails safe), and the same seed is run in
// both modes to compare them.
#include <doctest/doctest.h>

#include "dist_rig.hpp"

using namespace rel;

TEST_CASE("9 modules in distributed mode synchronise like centralized; killing the coordinator stops only the centralized collective") {
  // Per seed and mode: the legs run uncoupled (k = 0) for 5 s, then the
  // coupled table is pushed; the sync time counts from the instant the
  // collective runs it (distributed: the scheduled switch, every module on
  // its own tick). Then the steady r, then the coordinator is killed.
  const uint64_t seeds = trials(2, 20);
  double worst_sync[2] = {0, 0}, sum_sync[2] = {0, 0}, mean_r[2] = {0, 0}, low_r[2] = {1, 1};
  double r_after[2] = {1, 1}, r_at_switch_max = 0;
  size_t driving_after[2] = {kDistModules, kDistModules};
  int synced[2] = {0, 0};
  for (uint64_t s = 0; s < seeds; ++s) {
    for (int dist = 0; dist < 2; ++dist) {
      CAPTURE(s);
      CAPTURE(dist);
      DistRun e(seed_base() * 100 + s);
      e.push_and_start(dist == 1, 0.0f);
      e.run_s(5.0);
      if (dist == 1) REQUIRE(e.coord().distributed());
      const uint32_t coupled = e.push(kDistK);
      REQUIRE(e.run_until_table(coupled, 10.0));
      r_at_switch_max = std::max(r_at_switch_max, e.r_min());
      const double t = e.time_to_sync(0.9, 15.0);
      if (t >= 0) {
        ++synced[dist];
        sum_sync[dist] += t;
      }
      worst_sync[dist] = std::max(worst_sync[dist], t < 0 ? 1e9 : t);
      if (dist == 1) {
        // Every module switched at the gateway's instant (within the radio latency).
        CHECK(e.coord().distributed());
        for (size_t m = 0; m < kDistModules; ++m) CHECK(e.world->module(m).rows().table_hash == coupled);
      }
      e.run_s(2.0);  // settle
      const auto steady = e.steady_r(5.0);
      mean_r[dist] += steady.first / static_cast<double>(seeds);
      low_r[dist] = std::min(low_r[dist], steady.second);
      // The coordinator off the air for 10 s, then a cold start.
      REQUIRE(e.world->fault(proto::Fault::kill_coordinator, 0, 10000000) == Status::ok);
      e.run_s(1.0);  // past every fail-safe hold time
      const auto after = e.steady_r(8.0);
      r_after[dist] = std::min(r_after[dist], after.second);
      driving_after[dist] = std::min(driving_after[dist], e.modules_driving());
      if (dist == 1) {
        for (size_t m = 0; m < kDistModules; ++m) CHECK(e.world->module(m).state() == sg::ModuleState::distributed);
      } else {
        for (size_t m = 0; m < kDistModules; ++m) CHECK(e.world->module(m).failsafe());
      }
    }
  }
  const char* mode[2] = {"centralized", "distributed"};
  for (int d = 0; d < 2; ++d) {
    const std::string m = mode[d];
    figure(m + ": seeds reaching r > 0.9 (both subgraphs, true leg angles) within 15 s of the coupled table", 100.0 * synced[d] / seeds, "%",
           "100", synced[d] == static_cast<int>(seeds), seeds);
    figure(m + ": mean sync time from the table swap", synced[d] ? sum_sync[d] / synced[d] : 1e9, "s", "(info)", true, seeds);
    figure(m + ": slowest sync time from the table swap", worst_sync[d], "s", "<= 15", worst_sync[d] <= 15.0, seeds);
    figure(m + ": mean steady r (min of both sides, 5 s, 2 s after sync)", mean_r[d], "", "(info)", true, seeds);
    figure(m + ": lowest steady r before the coordinator was killed", low_r[d], "", "> 0.9", low_r[d] > 0.9, seeds);
    figure(m + ": lowest r in the 8 s after the kill (stopped legs keep their last angles)", r_after[d], "", d == 1 ? "> 0.9" : "(info)",
           d == 0 || r_after[d] > 0.9, seeds);
    figure(m + ": fewest modules still driving their legs after the kill", static_cast<double>(driving_after[d]), "",
           d == 1 ? "9" : "0", d == 1 ? driving_after[d] == kDistModules : driving_after[d] == 0, seeds);
  }
  figure("highest r when the coupled table took over (the uncoupled start)", r_at_switch_max, "", "(info)", true, seeds);
  CHECK(synced[0] == static_cast<int>(seeds));
  CHECK(synced[1] == static_cast<int>(seeds));
  CHECK(low_r[1] > 0.9);
  CHECK(r_after[1] > 0.9);
  CHECK(driving_after[1] == kDistModules);
  CHECK(driving_after[0] == 0);
}

namespace {

/// Frames from the coordinator to module m are dropped (m cannot hear the gateway).
void deafen_to_gateway(DistRun& e, uint32_t m, int kind = -1) {
  e.world->radio().filter = [m, kind](uint32_t dst, const sg::sim::RadioFrame& f) {
    const bool from_gateway = f.len > 4 && f.data[4] == sg::kCoordinatorId;
    const bool kind_ok = kind < 0 || (f.len > 1 && f.data[1] == static_cast<uint8_t>(kind));
    return dst == m + 1 && from_gateway && kind_ok;
  };
}

/// Whether a log event with this text prefix reached the host since the last call.
bool logged(DistRun& e, const std::string& prefix) {
  bool seen = false;
  for (const auto& f : sgtest::drain_frames(e.serial)) {
    if (f.msg_id != proto::Log::kId) continue;
    proto::Log lg;
    REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &lg) == Status::ok);
    const std::string text(lg.text.data, lg.text.data + lg.text.size);
    if (text.rfind(prefix, 0) == 0) seen = true;
  }
  return seen;
}

}  // namespace

TEST_CASE("distributed: a module that cannot hear the gateway is stopped by its neighbours' re-broadcast of the estop") {
  DistRun e(seed_base() * 100 + 7);
  e.push_and_start(true);
  REQUIRE(e.time_to_sync(0.9, 15.0) >= 0);
  deafen_to_gateway(e, 4);
  e.run_s(1.0);
  REQUIRE(e.world->module(4).state() == sg::ModuleState::distributed);  // the gateway is not needed
  REQUIRE(e.modules_driving() == kDistModules);
  const uint64_t t0 = e.world->now_us();
  REQUIRE(e.request(proto::RunControl{proto::RunOp::estop}) == Status::ok);
  while (!e.world->module(4).estopped() && e.world->now_us() - t0 < 1000000) e.world->step();
  const double ms = static_cast<double>(e.world->now_us() - t0) / 1000.0;
  figure("time for the estop to reach a module deaf to the gateway, by re-broadcast", ms, "ms", "<= 100", ms <= 100.0, 1);
  CHECK(e.world->module(4).estopped());
  CHECK(ms <= 100.0);
  e.run_s(0.2);
  CHECK(e.modules_driving() == 0);
  for (size_t m = 0; m < kDistModules; ++m) CHECK(e.world->module(m).estopped());
}

TEST_CASE("distributed: a push a module cannot stage aborts everywhere; one that misses the switch is reported out of date") {
  DistRun e(seed_base() * 100 + 8);
  e.push_and_start(true);
  REQUIRE(e.time_to_sync(0.9, 15.0) >= 0);
  const uint32_t old_hash = e.coord().table_hash();
  const Bytes next = complete_two_subgraph_table(kDistModules, 250.0f, 1000, 75000);
  const uint32_t next_hash = sg::crc32c(next.data(), next.size());
  {
    // Module 2 hears nothing of the gateway: it never stages the rows.
    deafen_to_gateway(e, 2);
    REQUIRE(sgtest::upload_table(next, [&e](const auto& m) { return e.request(m); }) == Status::ok);
    e.serial.out.clear();
    e.run_s(4.0);  // past the push timeout (40 ticks)
    CHECK(logged(e, "table push aborted, rows not staged by modules 2"));
    CHECK(e.coord().table_hash() == old_hash);
    CHECK(e.coord().push_hash() == 0);
    for (size_t m = 0; m < kDistModules; ++m) {
      CAPTURE(m);
      CHECK(e.world->module(m).rows().table_hash == old_hash);
      CHECK(e.world->module(m).staged_hash() == 0);  // the abort dropped every staging
      CHECK(e.world->module(m).state() == sg::ModuleState::distributed);
    }
    CHECK(e.r_min() > 0.9);
  }
  {
    // Module 6 stages the rows but misses every switch frame.
    deafen_to_gateway(e, 6, static_cast<int>(proto::RadioKind::table_switch));
    REQUIRE(sgtest::upload_table(next, [&e](const auto& m) { return e.request(m); }) == Status::ok);
    e.serial.out.clear();
    e.run_s(3.0);
    CHECK(e.coord().table_hash() == next_hash);
    for (size_t m = 0; m < kDistModules; ++m) {
      CAPTURE(m);
      CHECK(e.world->module(m).rows().table_hash == (m == 6 ? old_hash : next_hash));
    }
    CHECK(e.coord().out_of_date_modules() == (uint64_t{1} << 6));
    CHECK((e.coord().node_flags(12) & proto::NodeFlag::out_of_date) != 0);
    CHECK((e.coord().node_flags(10) & proto::NodeFlag::out_of_date) == 0);
    CHECK(logged(e, "modules out of date (another table): 6"));
  }
}

TEST_CASE("distributed: a module that reboots is armed, sent its rows and switched back in by the gateway") {
  DistRun e(seed_base() * 100 + 9);
  e.push_and_start(true);
  REQUIRE(e.time_to_sync(0.9, 15.0) >= 0);
  e.run_s(2.0);
  REQUIRE(e.coord().distributed());
  REQUIRE(e.world->fault(proto::Fault::reboot_module, 3, 0) == Status::ok);
  CHECK(e.world->module(3).state() == sg::ModuleState::disarmed);
  const uint64_t t0 = e.world->now_us();
  while (e.world->module(3).state() != sg::ModuleState::distributed && e.world->now_us() - t0 < 10000000) e.world->step();
  const double back_s = static_cast<double>(e.world->now_us() - t0) * 1e-6;
  figure("a rebooted module back in distributed mode after", back_s, "s", "<= 5", back_s <= 5.0, 1);
  CHECK(e.world->module(3).state() == sg::ModuleState::distributed);
  CHECK(e.coord().distributed());
  e.run_s(5.0);
  // It hears its neighbours again (they started new epochs for it) and is locked in.
  CHECK(e.world->module(3).state() == sg::ModuleState::distributed);
  CHECK(e.world->module(3).neighbours().heard(0));
  const auto steady = e.steady_r(3.0);
  CHECK(steady.second > 0.9);
  for (size_t m = 0; m < kDistModules; ++m) CHECK(e.world->module(m).state() == sg::ModuleState::distributed);
}
