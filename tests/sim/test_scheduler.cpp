// The emulator's scheduler with a fake world, a fake host port and a fake
// wall clock: lockstep stepping, realtime pacing, faults at their ticks,
// hosts that leave and come back, and its state machine pair by pair.
#include <doctest/doctest.h>

#include <vector>

#include "sg/sim/scheduler.hpp"

using namespace sg::sim;

namespace {

class FakeClock final : public WallClock {
 public:
  uint64_t now_us() override { return t_us; }
  uint64_t t_us = 1000000;
};

// A world whose step advances time by a fixed physics step and runs a tick
// every tick_us; sim_step requests are modelled by ticks_target.
class FakeWorld final : public SimTarget {
 public:
  void step() override {
    now += physics_us;
    ++steps;
    if (now % tick_us == 0) ++ticks;
  }
  void idle_poll() override { ++idle_polls; }
  uint64_t ticks_pending() const override { return target > ticks ? target - ticks : 0; }
  bool send_due_acks() override {
    if (ack_pending && ticks >= target) {
      ack_pending = false;
      ++acks;
      return true;
    }
    return false;
  }
  void cancel_sim_steps() override {
    target = ticks;
    ack_pending = false;
    ++cancels;
  }
  uint64_t now_us() const override { return now; }
  uint64_t ticks_run() const override { return ticks; }
  sg::Status fault(sg::proto::Fault f, uint32_t t, uint32_t) override {
    faults.push_back({ticks, f, t, 0});
    return t < 100 ? sg::Status::ok : sg::Status::bad_module;
  }
  void ask(uint64_t n) {
    target = ticks + n;
    ack_pending = true;
  }

  uint64_t now = 0, physics_us = 1000, tick_us = 10000;
  uint64_t ticks = 0, target = 0, steps = 0, idle_polls = 0, acks = 0, cancels = 0;
  bool ack_pending = false;
  std::vector<ScheduledFault> faults;  // at_tick holds the tick it ran at
};

// service() is the only place time passes, as in the real poll().
class FakePort final : public HostPort {
 public:
  explicit FakePort(FakeClock& c) : clock(c) {}
  bool connected() const override { return is_connected; }
  bool input_ended() const override { return ended; }
  bool output_failed() const override { return failed; }
  bool has_request() const override { return requests > 0; }
  bool output_congested() const override { return congested; }
  void service(int timeout_ms) override {
    ++services;
    waited_ms += timeout_ms;
    clock.t_us += static_cast<uint64_t>(timeout_ms) * 1000u;
    if (!is_connected && next_client_after_services > 0 && services >= next_client_after_services) {
      is_connected = true;
      ended = failed = false;
      next_client_after_services = 0;
    }
  }
  void drop_client() override {
    ++drops;
    is_connected = false;
  }
  bool accepts_new_clients() const override { return tcp; }

  FakeClock& clock;
  bool is_connected = true, ended = false, failed = false, congested = false, tcp = false;
  int requests = 0;
  uint64_t services = 0, waited_ms = 0, drops = 0, next_client_after_services = 0;
};

struct Rig {
  FakeClock clock;
  FakeWorld world;
  FakePort port{clock};
  Scheduler make(bool lockstep, std::vector<ScheduledFault> faults = {}) {
    return Scheduler(world, port, clock, lockstep, std::move(faults));
  }
};

void run_steps(Scheduler& s, int n) {
  for (int i = 0; i < n && s.step(); ++i) {
  }
}

}  // namespace

TEST_CASE("lockstep runs exactly the ticks asked for, acks them, then waits with time frozen") {
  Rig r;
  Scheduler s = r.make(true);
  s.start();
  r.world.ask(7);
  run_steps(s, 1000);
  CHECK(r.world.ticks == 7);
  CHECK(r.world.acks == 1);
  CHECK(r.world.now == 70000);
  CHECK(s.state() == SchedulerState::serving);
  CHECK(r.world.idle_polls > 0);  // requests are polled while time stands still
  const uint64_t now = r.world.now;
  run_steps(s, 100);
  CHECK(r.world.now == now);
}

TEST_CASE("lockstep does not step while the host's output is congested") {
  Rig r;
  Scheduler s = r.make(true);
  s.start();
  r.world.ask(5);
  r.port.congested = true;
  run_steps(s, 200);
  CHECK(r.world.ticks == 0);
  CHECK(r.port.waited_ms > 0);  // it waited for the reader instead of spinning
  r.port.congested = false;
  run_steps(s, 200);
  CHECK(r.world.ticks == 5);
}

TEST_CASE("realtime follows the wall clock and gives up lag it cannot catch up") {
  Rig r;
  Scheduler s = r.make(false);
  s.start();
  for (int i = 0; i < 50; ++i) {
    r.clock.t_us += 2000;  // 2 ms of wall time per iteration
    (void)s.step();
  }
  // 100 ms of wall time, and service() waits cost time too: never ahead of the clock by a step
  const uint64_t wall = r.clock.t_us - 1000000;
  CHECK(r.world.now <= wall + r.world.physics_us);
  CHECK(r.world.now + 5000 >= wall);
  CHECK(s.lag_given_up_us() == 0);

  r.clock.t_us += 5000000;  // the machine froze for 5 s
  (void)s.step();
  CHECK(s.lag_given_up_us() > 4000000);
  const uint64_t before = r.world.steps;
  (void)s.step();
  CHECK(r.world.steps - before <= static_cast<uint64_t>(Scheduler::kRealtimeStepBudget));
}

TEST_CASE("realtime ignores tick requests: the wall clock alone sets the pace") {
  Rig r;
  Scheduler s = r.make(false);
  s.start();
  r.world.target = 1000000;  // as if a sim_step had been taken (the world itself refuses it)
  r.clock.t_us += 30000;
  (void)s.step();
  CHECK(r.world.now <= 30000 + r.world.physics_us);
}

TEST_CASE("scheduled faults run when their tick count is reached, in tick order") {
  Rig r;
  Scheduler s = r.make(true, {{5, sg::proto::Fault::reboot_module, 2, 0},
                              {0, sg::proto::Fault::cut_link, 1, 0},
                              {3, sg::proto::Fault::encoder_off, 200, 0}});
  s.start();
  REQUIRE(r.world.faults.size() == 1);
  CHECK(r.world.faults[0].fault == sg::proto::Fault::cut_link);
  CHECK(r.world.faults[0].at_tick == 0);
  r.world.ask(10);
  run_steps(s, 1000);
  REQUIRE(r.world.faults.size() == 3);
  CHECK(r.world.faults[1].fault == sg::proto::Fault::encoder_off);
  CHECK(r.world.faults[1].at_tick == 3);
  CHECK(r.world.faults[2].fault == sg::proto::Fault::reboot_module);
  CHECK(r.world.faults[2].at_tick == 5);
  CHECK(s.faults_run() == 2);
  CHECK(s.faults_refused() == 1);  // target 200 is refused by the world and counted
}

TEST_CASE("a stdio host that closes its input after a sim_step still gets its ticks and ack") {
  Rig r;
  Scheduler s = r.make(true);
  s.start();
  r.world.ask(4);
  r.port.ended = true;
  run_steps(s, 1000);
  CHECK(r.world.ticks == 4);
  CHECK(r.world.acks == 1);
  CHECK(s.state() == SchedulerState::stopped);
}

TEST_CASE("a host that stops reading is let go even with ticks pending") {
  Rig r;
  Scheduler s = r.make(true);
  s.start();
  r.world.ask(1000000);
  run_steps(s, 10);
  r.port.ended = true;
  r.port.failed = true;
  run_steps(s, 10);
  CHECK(s.state() == SchedulerState::stopped);
  CHECK(r.world.ticks < 1000000);
}

TEST_CASE("over TCP a host that leaves is replaced by the next one; lockstep time waits meanwhile") {
  Rig r;
  r.port.tcp = true;
  Scheduler s = r.make(true);
  s.start();
  r.world.ask(3);
  run_steps(s, 100);
  CHECK(r.world.ticks == 3);
  r.port.ended = true;  // the host hung up
  (void)s.step();
  CHECK(s.state() == SchedulerState::no_client);
  CHECK(r.port.drops == 1);
  const uint64_t now = r.world.now;
  r.port.next_client_after_services = r.port.services + 5;
  run_steps(s, 3);
  CHECK(s.state() == SchedulerState::no_client);
  CHECK(r.world.now == now);
  run_steps(s, 5);
  CHECK(s.state() == SchedulerState::serving);
  r.world.ask(2);
  run_steps(s, 100);
  CHECK(r.world.ticks == 5);
  CHECK(r.world.acks == 2);
  CHECK(r.world.cancels == 1);
}

TEST_CASE("over TCP the ticks a vanished host asked for are forgotten, not run for the next one") {
  Rig r;
  r.port.tcp = true;
  Scheduler s = r.make(true);
  s.start();
  r.world.ask(1000000);
  run_steps(s, 10);
  r.port.failed = true;  // it stopped reading and was let go
  (void)s.step();
  CHECK(s.state() == SchedulerState::no_client);
  CHECK(r.world.ticks_pending() == 0);
  CHECK(r.world.acks == 0);
  const uint64_t ticks = r.world.ticks;
  r.port.next_client_after_services = r.port.services + 1;
  run_steps(s, 20);
  CHECK(s.state() == SchedulerState::serving);
  CHECK(r.world.ticks == ticks);
}

TEST_CASE("realtime keeps running while no TCP host is connected") {
  Rig r;
  r.port.tcp = true;
  r.port.is_connected = false;
  Scheduler s = r.make(false);
  s.start();
  r.clock.t_us += 50000;
  run_steps(s, 5);
  CHECK(s.state() == SchedulerState::no_client);
  CHECK(r.world.now >= 50000);
}

TEST_CASE("a stop request ends the run from any state, and waits are bounded") {
  for (const bool lockstep : {true, false}) {
    Rig r;
    Scheduler s = r.make(lockstep);
    s.start();
    run_steps(s, 20);
    volatile int flag = 1;
    s.run(&flag);
    CHECK(s.state() == SchedulerState::stopped);
    CHECK_FALSE(s.step());
  }
  Rig r;
  Scheduler s = r.make(true);
  s.start();
  uint64_t before = r.port.waited_ms;
  for (int i = 0; i < 50; ++i) {
    before = r.port.waited_ms;
    (void)s.step();
    CHECK(r.port.waited_ms - before <= static_cast<uint64_t>(Scheduler::kMaxWaitMs));
  }
}

TEST_CASE("the state machine, every state against every input that matters") {
  const SchedulerState all[] = {SchedulerState::no_client, SchedulerState::serving, SchedulerState::finishing,
                                SchedulerState::stopped};
  for (const SchedulerState s : all) {
    for (unsigned bits = 0; bits < 64; ++bits) {
      SchedulerInputs in;
      in.stop_requested = bits & 1u;
      in.connected = bits & 2u;
      in.input_ended = bits & 4u;
      in.output_failed = bits & 8u;
      in.work_left = bits & 16u;
      in.accepts_new_clients = bits & 32u;
      const SchedulerState gone = in.accepts_new_clients ? SchedulerState::no_client : SchedulerState::stopped;
      SchedulerState want = SchedulerState::stopped;
      if (in.stop_requested || s == SchedulerState::stopped) {
        want = SchedulerState::stopped;
      } else if (s == SchedulerState::no_client) {
        want = in.connected ? SchedulerState::serving : SchedulerState::no_client;
      } else if (!in.connected || in.output_failed) {
        want = gone;
      } else if (s == SchedulerState::serving) {
        want = !in.input_ended ? SchedulerState::serving : (in.work_left ? SchedulerState::finishing : gone);
      } else {  // finishing
        want = in.work_left ? SchedulerState::finishing : gone;
      }
      INFO(scheduler_state_name(s), " inputs ", bits);
      CHECK(next_scheduler_state(s, in) == want);
    }
  }
}
