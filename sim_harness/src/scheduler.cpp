#include "sg/sim/scheduler.hpp"

#include <algorithm>
#include <cstdio>

namespace sg::sim {

SchedulerState next_scheduler_state(SchedulerState s, const SchedulerInputs& in) {
  if (in.stop_requested) return SchedulerState::stopped;
  // Where a host that leaves takes us: the next one over TCP, the end otherwise.
  const SchedulerState gone = in.accepts_new_clients ? SchedulerState::no_client : SchedulerState::stopped;
  switch (s) {
    case SchedulerState::no_client:
      return in.connected ? SchedulerState::serving : SchedulerState::no_client;
    case SchedulerState::serving:
      if (!in.connected || in.output_failed) return gone;
      // A piped script may close its input right after a sim_step: finish what it asked for.
      if (in.input_ended) return in.work_left ? SchedulerState::finishing : gone;
      return SchedulerState::serving;
    case SchedulerState::finishing:
      // Nobody can read the result any more, or nothing is left to do.
      if (!in.connected || in.output_failed || !in.work_left) return gone;
      return SchedulerState::finishing;
    case SchedulerState::stopped:
      return SchedulerState::stopped;
  }
  return SchedulerState::stopped;
}

const char* scheduler_state_name(SchedulerState s) {
  switch (s) {
    case SchedulerState::no_client: return "no_client";
    case SchedulerState::serving: return "serving";
    case SchedulerState::finishing: return "finishing";
    case SchedulerState::stopped: return "stopped";
  }
  return "?";
}

Scheduler::Scheduler(SimTarget& world, HostPort& port, WallClock& clock, bool lockstep,
                     std::vector<ScheduledFault> faults)
    : world_(world), port_(port), clock_(clock), lockstep_(lockstep), faults_(std::move(faults)) {
  std::stable_sort(faults_.begin(), faults_.end(),
                   [](const ScheduledFault& a, const ScheduledFault& b) { return a.at_tick < b.at_tick; });
}

void Scheduler::start() {
  run_due_faults();
  wall0_us_ = clock_.now_us();
  world0_us_ = world_.now_us();
}

void Scheduler::run_due_faults() {
  while (next_fault_ < faults_.size() && faults_[next_fault_].at_tick <= world_.ticks_run()) {
    const ScheduledFault& f = faults_[next_fault_++];
    const Status s = world_.fault(f.fault, f.target, f.value);
    if (s == Status::ok) {
      ++faults_run_;
    } else {
      ++faults_refused_;
      std::fprintf(stderr, "syncgraph-emu: --fault at tick %llu refused: %s\n",
                   static_cast<unsigned long long>(f.at_tick), status_name(s));
    }
  }
}

void Scheduler::enter(SchedulerState next) {
  if (next == state_) return;
  const bool had_client = state_ == SchedulerState::serving || state_ == SchedulerState::finishing;
  if (had_client && next == SchedulerState::no_client) {
    port_.drop_client();
    world_.cancel_sim_steps();
  }
  state_ = next;
}

bool Scheduler::step() {
  if (state_ == SchedulerState::stopped) return false;
  // Acks of finished sim_steps go out before anything else is decided, so a
  // host that closed its input right after asking still gets its last ack.
  if (lockstep_ && port_.connected() && !port_.output_failed()) (void)world_.send_due_acks();
  SchedulerInputs in;
  in.stop_requested = stop_requested_;
  in.connected = port_.connected();
  in.input_ended = port_.input_ended();
  in.output_failed = port_.output_failed();
  in.work_left = port_.has_request() || (lockstep_ && world_.ticks_pending() > 0);
  in.accepts_new_clients = port_.accepts_new_clients();
  enter(next_scheduler_state(state_, in));
  switch (state_) {
    case SchedulerState::no_client:
      if (lockstep_) port_.service(kMaxWaitMs);  // time is frozen until a host asks for ticks
      else advance_realtime();
      return true;
    case SchedulerState::serving:
    case SchedulerState::finishing:
      if (lockstep_) advance_lockstep();
      else advance_realtime();
      return true;
    case SchedulerState::stopped:
      return false;
  }
  return false;
}

void Scheduler::run(const volatile int* stop_flag) {
  for (;;) {
    if (stop_flag != nullptr && *stop_flag != 0) request_stop();
    if (!step()) return;
  }
}

void Scheduler::advance_lockstep() {
  if (world_.ticks_pending() > 0) {
    // Running ahead of a reader would only pile telemetry up (or, past the
    // link's threshold, drop it): wait for it instead, time is ours to hold.
    if (port_.output_congested()) {
      port_.service(kMaxWaitMs);
      return;
    }
    world_.step();
    run_due_faults();
    if ((++steps_ & 63u) == 0) port_.service(0);
    return;
  }
  world_.idle_poll();
  if (world_.ticks_pending() > 0 || port_.has_request()) return;
  port_.service(kMaxWaitMs);  // nothing to do until the host sends something
}

void Scheduler::advance_realtime() {
  const uint64_t target = world0_us_ + (clock_.now_us() - wall0_us_) - behind_us_;
  for (int budget = kRealtimeStepBudget; world_.now_us() < target && budget > 0; --budget) {
    world_.step();
    run_due_faults();
  }
  // Never spiral: time the CPU could not keep up with is given up, not owed.
  if (world_.now_us() + kMaxLagUs < target) behind_us_ += target - world_.now_us();
  const uint64_t ahead_us = world_.now_us() > target ? world_.now_us() - target : 0;
  port_.service(static_cast<int>(std::min<uint64_t>(ahead_us / 1000u, 5)));
}

}  // namespace sg::sim
