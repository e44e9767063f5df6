// Distributed mode on the emulator's world: the collective synchronises with
// every module computing its own legs, keeps doing so when the coordinator
// is killed (where centralized mode fails safe), and the same seed is run in
// both modes to compare them.
#include <doctest/doctest.h>

#include "dist_rig.hpp"

using namespace rel;

TEST_CASE("9 modules in distributed mode synchronise like centralized; killing the coordinator stops only the centralized collective") {
  const uint64_t seeds = trials(2, 20);
  double worst_sync[2] = {0, 0}, mean_r[2] = {0, 0}, low_r[2] = {1, 1};
  double r_before[2] = {1, 1}, r_after[2] = {1, 1};
  size_t driving_after[2] = {kDistModules, kDistModules};
  int synced[2] = {0, 0};
  for (uint64_t s = 0; s < seeds; ++s) {
    for (int dist = 0; dist < 2; ++dist) {
      CAPTURE(s);
      CAPTURE(dist);
      DistRun e(seed_base() * 100 + s);
      e.push_and_start(dist == 1);
      const double t = e.time_to_sync(0.9, 15.0);
      if (t >= 0) ++synced[dist];
      worst_sync[dist] = std::max(worst_sync[dist], t < 0 ? 1e9 : t);
      if (dist == 1) CHECK(e.coord().distributed());
      const auto steady = e.steady_r(5.0);
      mean_r[dist] += steady.first / static_cast<double>(seeds);
      low_r[dist] = std::min(low_r[dist], steady.second);
      r_before[dist] = std::min(r_before[dist], steady.second);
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
    figure(m + ": seeds reaching r > 0.9 (both subgraphs, true leg angles) within 15 s", 100.0 * synced[d] / seeds, "%",
           "100", synced[d] == static_cast<int>(seeds), seeds);
    figure(m + ": slowest sync time", worst_sync[d], "s", "<= 15", worst_sync[d] <= 15.0, seeds);
    figure(m + ": mean steady r (min of both sides, 5 s after sync)", mean_r[d], "", "(info)", true, seeds);
    figure(m + ": lowest steady r before the coordinator was killed", r_before[d], "", "> 0.9", r_before[d] > 0.9, seeds);
    figure(m + ": lowest r in the 8 s after the kill (legs stopped keep their last angles)", r_after[d], "", "(info)",
           true, seeds);
    figure(m + ": fewest modules still driving their legs after the kill", static_cast<double>(driving_after[d]), "",
           d == 1 ? "9" : "0", d == 1 ? driving_after[d] == kDistModules : driving_after[d] == 0, seeds);
  }
  CHECK(synced[0] == static_cast<int>(seeds));
  CHECK(synced[1] == static_cast<int>(seeds));
  CHECK(r_before[1] > 0.9);
  CHECK(r_after[1] > 0.9);
  CHECK(driving_after[1] == kDistModules);
  CHECK(driving_after[0] == 0);
}
