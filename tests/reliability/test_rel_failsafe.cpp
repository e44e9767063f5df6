// A module that stops hearing commands must bring its legs to rest on its own
// (fail-safe) and wait at 0 for the host's arm, and an emergency stop must
// reach every module through a lossy radio and stay latched across reboots
// until the host arms again: the real Coordinator and Modules on the
// emulator's radio channel.
#include <doctest/doctest.h>

#include "rel_rig.hpp"

using namespace rel;

namespace {

constexpr uint32_t kLossyRearmMs = 2000;

bool legs_at_zero(const SimPwm& pwm) { return pwm.comparator(sg::Side::left) == 0 && pwm.comparator(sg::Side::right) == 0; }

bool is_control(const RadioFrame& f) { return f.len > 1 && f.data[1] == static_cast<uint8_t>(proto::RadioKind::control); }

}  // namespace

TEST_CASE("a module whose commands stop at a random phase holds them <= 3 ticks, is at 0 by 500 ms and stays at 0 until the host arms") {
  const uint64_t n = trials(12, 1000);
  uint64_t worst_missed_ticks = 0;
  double worst_zero_ms = 0;
  uint64_t held_other_value = 0;  // outputs that changed to anything but the held command or 0
  uint64_t woke_without_fresh_arm = 0;
  uint64_t not_rearmed = 0;
  uint64_t replayed_arms = 0;
  for (uint64_t trial = 0; trial < n; ++trial) {
    Rng rng(seed_base() * 7777 + trial);
    RigOptions o;
    o.seed = seed_base() * 1000 + trial;
    Rig r(o);
    std::vector<Bytes> recorded_arms;
    r.bus().filter = [&](uint32_t, const RadioFrame& f) {
      if (is_control(f) && recorded_arms.size() < 64) recorded_arms.emplace_back(f.data, f.data + f.len);
      return false;
    };
    r.start_default();
    r.run_us(1500000);
    REQUIRE(r.all_armed());
    r.run_us(100 * (1 + rng.below(750)), 100);  // a random phase within a tick
    const size_t m_count = r.modules();
    std::vector<uint16_t> held(2 * m_count);
    for (size_t m = 0; m < m_count; ++m) REQUIRE((r.pwm(m).comparator(sg::Side::left) != 0 || r.pwm(m).comparator(sg::Side::right) != 0));
    for (size_t m = 0; m < m_count; ++m) {
      r.bus().set_cut(m, Direction::down, true);
      r.module(m).poll();  // frames already in flight when the link died still land, at this instant
      held[2 * m] = r.pwm(m).comparator(sg::Side::left);
      held[2 * m + 1] = r.pwm(m).comparator(sg::Side::right);
    }
    const uint64_t cut_us = r.now_us();
    const uint64_t ticks_at_cut = r.ticks_run();
    std::vector<int64_t> zero_at(m_count, -1);
    std::vector<uint64_t> missed(m_count, 0);
    r.world.on_tick = [&] {
      for (size_t m = 0; m < m_count; ++m)
        if (zero_at[m] < 0) missed[m] = r.ticks_run() - ticks_at_cut;  // commands sent while this module still held
    };
    r.on_step = [&] {
      for (size_t m = 0; m < m_count; ++m) {
        const SimPwm& pwm = r.pwm(m);
        for (int s = 0; s < 2; ++s)
          if (pwm.comparator(s == 0 ? sg::Side::left : sg::Side::right) != 0 && pwm.comparator(s == 0 ? sg::Side::left : sg::Side::right) != held[2 * m + s]) ++held_other_value;
        if (zero_at[m] < 0 && legs_at_zero(pwm)) zero_at[m] = static_cast<int64_t>(r.now_us() - cut_us);
      }
    };
    r.run_us(600000, 500);
    for (size_t m = 0; m < m_count; ++m) {
      REQUIRE(zero_at[m] >= 0);
      worst_zero_ms = std::max(worst_zero_ms, zero_at[m] / 1000.0);
      worst_missed_ticks = std::max(worst_missed_ticks, missed[m]);
    }
    // Frames return, but fresh control frames are held back and only old
    // recorded arms are replayed: the legs must stay at 0.
    r.world.on_tick = nullptr;
    r.on_step = nullptr;
    for (size_t m = 0; m < m_count; ++m) r.bus().set_cut(m, Direction::down, false);
    r.bus().filter = [](uint32_t dst, const RadioFrame& f) { return dst != 0 && is_control(f); };
    std::vector<uint32_t> replayed_before(m_count);
    for (size_t m = 0; m < m_count; ++m) replayed_before[m] = r.module(m).stat(proto::Stat::radio_replayed);
    for (int k = 0; k < 10; ++k) {
      for (const Bytes& f : recorded_arms)
        for (size_t m = 0; m < m_count; ++m) r.bus().inject(m + 1, f.data(), f.size());
      r.run_us(100000);
      for (size_t m = 0; m < m_count; ++m)
        if (!legs_at_zero(r.pwm(m)) || r.module(m).armed()) ++woke_without_fresh_arm;
    }
    for (size_t m = 0; m < m_count; ++m)
      replayed_arms += r.module(m).stat(proto::Stat::radio_replayed) - replayed_before[m];
    // The rig keeps the coordinator's default re-arm policy (never): this
    // check is about the module's fail-safe, so only the host's arm may end
    // it. Its fresh arm frames get through and the legs run again.
    r.bus().filter = nullptr;
    r.run_us(500000);
    for (size_t m = 0; m < m_count; ++m)
      if (r.module(m).armed() || !legs_at_zero(r.pwm(m))) ++woke_without_fresh_arm;
    REQUIRE(r.run_op(proto::RunOp::arm) == Status::ok);
    r.run_us(500000);
    for (size_t m = 0; m < m_count; ++m)
      if (!r.module(m).armed() || legs_at_zero(r.pwm(m))) ++not_rearmed;
  }
  const double tick_ms = 75.0;
  figure("most coordinator ticks a module kept its last comparator after the cut", static_cast<double>(worst_missed_ticks),
         "ticks", "<= 3", worst_missed_ticks <= 3, n);
  figure("latest time from the cut to both legs at comparator 0", worst_zero_ms, "ms", "<= 500", worst_zero_ms <= 500, n);
  figure("latest time to 0 in tick periods", worst_zero_ms / tick_ms, "ticks", "(3.5-tick hold)", true, n);
  figure("output changes to a value other than the held command or 0", static_cast<double>(held_other_value), "writes",
         "0", held_other_value == 0, n);
  figure("module samples not at 0 or armed while only recorded arms were replayed, or before the host armed",
         static_cast<double>(woke_without_fresh_arm), "samples", "0", woke_without_fresh_arm == 0, n);
  figure("recorded arm frames refused as replays", static_cast<double>(replayed_arms), "frames", "> 0", replayed_arms > 0, n);
  figure("modules not running again 500 ms after the host's arm", static_cast<double>(not_rearmed),
         "modules", "0", not_rearmed == 0, n);
  CHECK(worst_missed_ticks <= 3);
  CHECK(worst_zero_ms <= 500.0);
  CHECK(held_other_value == 0);
  CHECK(woke_without_fresh_arm == 0);
  CHECK(replayed_arms > 0);
  CHECK(not_rearmed == 0);
}

TEST_CASE("an emergency stop under 30 % loss reaches all 9 modules and stays latched through a coordinator and a module reboot until the host arms") {
  const uint64_t n = trials(8, 1000);
  std::vector<double> stop_ms;
  uint64_t never_stopped = 0;
  uint64_t unlatched_after_reboot = 0;
  uint64_t start_accepted_while_latched = 0;
  uint64_t not_running_after_arm = 0;
  for (uint64_t trial = 0; trial < n; ++trial) {
    Rng rng(seed_base() * 5555 + trial);
    RigOptions o;
    o.seed = seed_base() * 2000 + trial;
    Rig r(o);
    RadioParams lossy = clean_channel();
    lossy.loss = 0.3;
    r.bus().set_params(lossy);
    // At 30 % loss a module now and then misses 4 ticks in a row and trips
    // its fail-safe. This check is about the estop, so the rig forgives
    // fail-safes of up to 2 s as a host in a lossy room would; the stop
    // must stay latched with that policy in force (the policy never lifts one).
    REQUIRE(r.set_rearm_policy(kLossyRearmMs) == Status::ok);
    r.start_default();
    for (int k = 0; k < 50 && !r.all_armed(); ++k) r.run_us(100000);
    REQUIRE(r.all_armed());
    r.run_us(100 * (1 + rng.below(750)), 100);
    const size_t m_count = r.modules();
    const uint64_t t0 = r.now_us();
    REQUIRE(r.run_op(proto::RunOp::estop) == Status::ok);
    std::vector<int64_t> at(m_count, -1);
    r.on_step = [&] {
      for (size_t m = 0; m < m_count; ++m)
        if (at[m] < 0 && legs_at_zero(r.pwm(m)) && r.module(m).estopped()) at[m] = static_cast<int64_t>(r.now_us() - t0);
    };
    for (size_t m = 0; m < m_count; ++m)  // the request itself may already have reached them
      if (legs_at_zero(r.pwm(m)) && r.module(m).estopped()) at[m] = 0;
    r.run_us(600000);
    r.on_step = nullptr;
    for (size_t m = 0; m < m_count; ++m) {
      if (at[m] < 0) {
        ++never_stopped;
        stop_ms.push_back(1e9);
      } else {
        stop_ms.push_back(at[m] / 1000.0);
      }
    }
    // The coordinator reboots (store kept) and a module reboots: the stop holds.
    REQUIRE(r.boot_coordinator() == Status::ok);
    REQUIRE(r.boot_module(rng.below(static_cast<uint32_t>(m_count))) == Status::ok);
    REQUIRE(r.set_rearm_policy(kLossyRearmMs) == Status::ok);  // the reboot forgot it
    REQUIRE(r.push_table(complete_two_subgraph_table(m_count, 300.0f, 1000, o.tick_us)) == Status::ok);
    if (r.run_op(proto::RunOp::start) == Status::ok) ++start_accepted_while_latched;
    r.run_us(1000000);
    if (!r.coord().estopped()) ++unlatched_after_reboot;
    for (size_t m = 0; m < m_count; ++m)
      if (!legs_at_zero(r.pwm(m)) || !r.module(m).estopped()) ++unlatched_after_reboot;
    // The host clears it: arm, start, and the modules run again.
    REQUIRE(r.run_op(proto::RunOp::arm) == Status::ok);
    REQUIRE(r.run_op(proto::RunOp::start) == Status::ok);
    for (int k = 0; k < 50 && !r.all_armed(); ++k) r.run_us(100000);
    r.run_us(1000000);  // an armed module waits at 0 for its first fresh command: give lossy ticks time
    for (size_t m = 0; m < m_count; ++m)
      if (!r.module(m).armed() || legs_at_zero(r.pwm(m))) ++not_running_after_arm;
  }
  std::sort(stop_ms.begin(), stop_ms.end());
  const double within150 =
      static_cast<double>(std::count_if(stop_ms.begin(), stop_ms.end(), [](double v) { return v <= 150.0; })) /
      static_cast<double>(stop_ms.size());
  const double worst = stop_ms.back();
  const double p999 = stop_ms[static_cast<size_t>(0.999 * static_cast<double>(stop_ms.size() - 1))];
  figure("modules at 0 within 150 ms of the estop request", 100.0 * within150, "%", ">= 99.9", within150 >= 0.999, n);
  figure("latest module at 0", worst, "ms", "<= 500", worst <= 500.0, n);
  figure("99.9th percentile time to 0", p999, "ms", "(info)", true, n);
  figure("module stops measured", static_cast<double>(stop_ms.size()), "modules", "= 9 x trials", stop_ms.size() == 9 * n, n);
  figure("stop not latched after the coordinator and a module rebooted", static_cast<double>(unlatched_after_reboot),
         "devices", "0", unlatched_after_reboot == 0, n);
  figure("start accepted while the stop was latched", static_cast<double>(start_accepted_while_latched), "requests", "0",
         start_accepted_while_latched == 0, n);
  figure("re-arm policy the rig set for the 30 % loss (fail-safes forgiven up to)", kLossyRearmMs, "ms", "(choice)",
         true, n);
  figure("modules not running 1 s after the host armed and started and all modules reported armed",
         static_cast<double>(not_running_after_arm), "modules",
         "0", not_running_after_arm == 0, n);
  CHECK(never_stopped == 0);
  CHECK(within150 >= 0.999);
  CHECK(worst <= 500.0);
  CHECK(unlatched_after_reboot == 0);
  CHECK(start_accepted_while_latched == 0);
  CHECK(not_running_after_arm == 0);
}
