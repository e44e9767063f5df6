// A long run with radio counters starting near 2^32 on
// every device, so that every sender wraps (and starts a new epoch) during
// the run: no reject storm at the wrap, no false accept of injected replays
// and forgeries, no heap use by the core, zero missed tick deadlines.
#include <doctest/doctest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "accept_log.hpp"

// Heap allocations are counted while `g_count_allocs` is set (during the
// run, whose medium and rig use no heap per step), so the figure is the
// core's own heap use after start-up, which must be zero.
namespace {
std::atomic<bool> g_count_allocs{false};
std::atomic<uint64_t> g_allocs{0};
}  // namespace

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // malloc/free behind new/delete is the point here
#endif
void* operator new(size_t n) {
  if (g_count_allocs.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }

using namespace rel;

TEST_CASE("a long run across the radio counter wrap: no reject storm, no false accept, no heap, no missed tick") {
  // full: 24 h of 75 ms ticks; small: 10 minutes. Counters start so that the
  // modules wrap after ~1/4 and the coordinator after ~1/2 of the run.
  const uint64_t seconds = trials(600, 24 * 3600);
  const uint64_t ticks = seconds * 1000000 / 75000;
  RigOptions o;
  o.seed = seed_base() * 88;
  o.telemetry = false;  // the memory serial would grow without a host reading it
  o.first_counter = static_cast<uint32_t>(0xFFFFFFFFull - ticks / 2);  // coordinator: ~1 frame per tick
  // Modules send 1 report per 15 ms (5 per tick): start them so they wrap at ~1/4 of the run.
  o.module_first_counter = static_cast<uint32_t>(0xFFFFFFFFull - (5 * ticks) / 4);
  Rig r(o);
  r.start_default();
  r.run_us(1000000);
  REQUIRE(r.all_armed());
  const uint32_t coord_epoch0 = r.coord().epoch();
  std::vector<uint32_t> mod_epoch0;
  for (size_t md = 0; md < r.modules(); ++md) mod_epoch0.push_back(r.module(md).epoch());

  // Every simulated minute: replay a frame recorded a minute earlier and a
  // forged one to every receiver; around the wraps this includes frames of
  // the epoch just left.
  std::array<RadioFrame, 4> old_down{}, old_up{};  // fixed: the recorder must not allocate inside core calls
  size_t n_down = 0, n_up = 0;
  uint64_t injected = 0;
  uint64_t rejects_before = 0;
  auto rejects = [&] {
    uint64_t n = r.coord().stat(proto::Stat::radio_replayed) + r.coord().stat(proto::Stat::radio_bad_tag) +
                 r.coord().stat(proto::Stat::radio_malformed);
    for (size_t md = 0; md < r.modules(); ++md)
      n += r.module(md).stat(proto::Stat::radio_replayed) + r.module(md).stat(proto::Stat::radio_bad_tag) +
           r.module(md).stat(proto::Stat::radio_malformed);
    return n;
  };
  rejects_before = rejects();
  r.bus().filter = [&](uint32_t dst, const RadioFrame& f) {
    if (dst == 0 && n_up < old_up.size()) old_up[n_up++] = f;
    if (dst == 1 && n_down < old_down.size()) old_down[n_down++] = f;
    return false;
  };
  AcceptLog acc(r);
  const uint64_t ticks_start = r.ticks_run();
  const uint32_t overruns0 = r.coord().stat(proto::Stat::tick_overruns);
  uint64_t false_accepts = 0;
  g_allocs = 0;
  for (uint64_t minute = 0; minute < seconds / 60; ++minute) {
    g_count_allocs = true;
    r.run_us(60000000, 5000);  // 5 ms steps: modules still report every 15 ms
    g_count_allocs = false;
    // replay last minute's recordings and one forgery each, attributing acceptance frame by frame
    r.bus().observer = &acc;
    const size_t before = acc.log.size();
    for (size_t k = 0; k < n_up; ++k) {
      Bytes f(old_up[k].data, old_up[k].data + old_up[k].len);
      acc.mark_injected(f);
      r.bus().inject(0, f.data(), f.size());
      r.coord().poll();
      f[f.size() / 2] ^= 0x10;
      acc.mark_injected(f);
      r.bus().inject(0, f.data(), f.size());
      r.coord().poll();
      injected += 2;
    }
    for (size_t k = 0; k < n_down; ++k) {
      Bytes f(old_down[k].data, old_down[k].data + old_down[k].len);
      acc.mark_injected(f);
      r.bus().inject(1, f.data(), f.size());
      r.module(0).poll();
      f[f.size() / 2] ^= 0x10;
      acc.mark_injected(f);
      r.bus().inject(1, f.data(), f.size());
      r.module(0).poll();
      injected += 2;
    }
    acc.close_all();
    r.bus().observer = nullptr;
    for (size_t i = before; i < acc.log.size(); ++i)
      if (acc.log[i].injected && acc.log[i].accepted) ++false_accepts;
    n_up = n_down = 0;
  }
  const uint64_t ticks_done = r.ticks_run() - ticks_start;
  const uint64_t expected_ticks = (seconds / 60) * 60 * 1000000 / 75000;
  const uint64_t live_rejects = rejects() - rejects_before - injected;  // everything else that was refused
  uint64_t modules_wrapped = 0, modules_running = 0;
  for (size_t m = 0; m < r.modules(); ++m) {
    if (r.module(m).epoch() > mod_epoch0[m]) ++modules_wrapped;
    if (r.module(m).armed() && (r.pwm(m).comparator(sg::Side::left) != 0 || r.pwm(m).comparator(sg::Side::right) != 0)) ++modules_running;
  }
  const bool coord_wrapped = r.coord().epoch() > coord_epoch0;
  const uint32_t overruns = r.coord().stat(proto::Stat::tick_overruns) - overruns0;
  figure("simulated time", static_cast<double>(seconds) / 3600.0, "h", "24 h (full)", true, ticks_done);
  figure("coordinator ticks run / due", static_cast<double>(ticks_done) / static_cast<double>(expected_ticks), "ratio", "1",
         ticks_done == expected_ticks, ticks_done);
  figure("tick deadlines missed (tick_overruns)", overruns, "ticks", "0", overruns == 0, ticks_done);
  figure("senders that wrapped their counter into a new epoch", static_cast<double>(modules_wrapped + (coord_wrapped ? 1 : 0)),
         "senders", "10 (all)", modules_wrapped == r.modules() && coord_wrapped, ticks_done);
  figure("live frames refused over the whole run (lossless medium: a reject storm shows here)", static_cast<double>(live_rejects),
         "frames", "0", live_rejects == 0, ticks_done);
  figure("injected replays and forgeries accepted", static_cast<double>(false_accepts), "frames", "0", false_accepts == 0, injected);
  figure("heap allocations during the run (core after start-up)", static_cast<double>(g_allocs.load()), "allocations", "0",
         g_allocs.load() == 0, ticks_done);
  figure("modules still armed and driving at the end", static_cast<double>(modules_running), "modules", "9",
         modules_running == r.modules(), ticks_done);
  CHECK(ticks_done == expected_ticks);
  CHECK(overruns == 0);
  CHECK(modules_wrapped == r.modules());
  CHECK(coord_wrapped);
  CHECK(live_rejects == 0);
  CHECK(injected > 0);
  CHECK(false_accepts == 0);
  CHECK(g_allocs.load() == 0);
  CHECK(modules_running == r.modules());
}
