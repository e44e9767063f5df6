// The emulator's scheduler: decides, one iteration at a time, whether the
// world steps, waits for its host or lets the host go. It owns the wall
// clock behind one step function (the SITL pattern), so tests drive it with a
// fake clock and a fake port and see exactly what a run would do.
//
// Lockstep: time advances only by the ticks sim_step requests asked for;
// between them the world is polled with time frozen. The scheduler does not
// step while the host's output queue is congested, so a slow reader loses
// nothing and the same requests give the same bytes.
// Realtime: the world follows the wall clock; when the CPU falls far behind
// the lost time is given up instead of being caught up in a burst.
//
// Faults given on the command line run as soon as their tick count is
// reached. Over TCP a host that leaves is replaced by the next one (the ticks
// it asked for and did not wait for are forgotten, so the next host is
// answered at once), and a pty serves the next program that opens it; with
// stdio the emulator ends when its host is gone.
#pragma once

#include <cstdint>
#include <vector>

#include "sg/sim/cli_options.hpp"

namespace sg::sim {

/// Monotonic wall time in microseconds.
class WallClock {
 public:
  virtual ~WallClock() = default;
  virtual uint64_t now_us() = 0;
};

/// The host side as the scheduler sees it: a connection that may come and go.
class HostPort {
 public:
  virtual ~HostPort() = default;
  virtual bool connected() const = 0;
  /// The host can send nothing more.
  virtual bool input_ended() const = 0;
  /// The host cannot or will not take output any more.
  virtual bool output_failed() const = 0;
  /// A complete request frame is waiting.
  virtual bool has_request() const = 0;
  /// The host reads too slowly for lockstep to run further ahead.
  virtual bool output_congested() const = 0;
  /// Waits up to timeout_ms for I/O (or for a client), moves bytes, refuses
  /// extra clients. Never waits longer; a signal may end the wait early.
  virtual void service(int timeout_ms) = 0;
  /// Lets the current host go (TCP: waits for the next one).
  virtual void drop_client() = 0;
  /// True when another host may connect after this one leaves (TCP).
  virtual bool accepts_new_clients() const = 0;
};

/// What the scheduler drives: the World's stepping interface.
class SimTarget {
 public:
  virtual ~SimTarget() = default;
  virtual void step() = 0;
  virtual void idle_poll() = 0;
  virtual uint64_t ticks_pending() const = 0;
  virtual bool send_due_acks() = 0;
  /// The host that asked for the pending ticks is gone: forget them.
  virtual void cancel_sim_steps() = 0;
  virtual uint64_t now_us() const = 0;
  virtual uint64_t ticks_run() const = 0;
  [[nodiscard]] virtual Status fault(proto::Fault f, uint32_t target, uint32_t value) = 0;
};

enum class SchedulerState : uint8_t {
  no_client,  ///< TCP, nobody connected: lockstep time frozen, realtime runs on
  serving,    ///< a host is connected and can send requests
  finishing,  ///< the host's input ended: run the ticks it asked for, then let it go
  stopped,    ///< asked to stop, or the only host is gone: run() returns
};

/// What one iteration observed; the input of the transition function.
struct SchedulerInputs {
  bool stop_requested = false;
  bool connected = false;
  bool input_ended = false;
  bool output_failed = false;
  bool work_left = false;  ///< requests waiting or lockstep ticks pending
  bool accepts_new_clients = false;
};

/// The whole state machine: where the scheduler goes from s given what it saw.
SchedulerState next_scheduler_state(SchedulerState s, const SchedulerInputs& in);
const char* scheduler_state_name(SchedulerState s);

class Scheduler {
 public:
  /// Longest single wait: bounds how late a stop request is noticed.
  static constexpr int kMaxWaitMs = 200;
  /// Realtime: world steps per iteration before I/O gets a turn.
  static constexpr int kRealtimeStepBudget = 200;
  /// Realtime: a lag beyond this is given up rather than caught up.
  static constexpr uint64_t kMaxLagUs = 100000;

  Scheduler(SimTarget& world, HostPort& port, WallClock& clock, bool lockstep, std::vector<ScheduledFault> faults);

  /// Runs the faults due at tick 0; call once before the first step().
  void start();
  /// One iteration: observe, transition, act. Returns false once stopped.
  bool step();
  /// Iterates until stopped (or stop_flag becomes non-zero).
  void run(const volatile int* stop_flag);
  void request_stop() { stop_requested_ = true; }

  SchedulerState state() const { return state_; }
  uint64_t faults_run() const { return faults_run_; }
  uint64_t faults_refused() const { return faults_refused_; }
  /// Realtime: wall time given up because the CPU could not keep up.
  uint64_t lag_given_up_us() const { return behind_us_; }

 private:
  void enter(SchedulerState next);
  void run_due_faults();
  void advance_lockstep();
  void advance_realtime();

  SimTarget& world_;
  HostPort& port_;
  WallClock& clock_;
  bool lockstep_;
  std::vector<ScheduledFault> faults_;  // sorted by tick
  size_t next_fault_ = 0;
  uint64_t faults_run_ = 0;
  uint64_t faults_refused_ = 0;
  SchedulerState state_ = SchedulerState::no_client;
  bool stop_requested_ = false;
  uint64_t steps_ = 0;
  uint64_t wall0_us_ = 0;
  uint64_t world0_us_ = 0;
  uint64_t behind_us_ = 0;
};

}  // namespace sg::sim

namespace sg::sim {

/// The World behind the scheduler's interface (forwarding only).
class WorldTarget final : public SimTarget {
 public:
  explicit WorldTarget(World& w) : w_(w) {}
  void step() override { w_.step(); }
  void idle_poll() override { w_.idle_poll(); }
  uint64_t ticks_pending() const override { return w_.ticks_pending(); }
  bool send_due_acks() override { return w_.send_due_acks(); }
  void cancel_sim_steps() override { w_.cancel_sim_steps(); }
  uint64_t now_us() const override { return w_.now_us(); }
  uint64_t ticks_run() const override { return w_.ticks_run(); }
  [[nodiscard]] Status fault(proto::Fault f, uint32_t target, uint32_t value) override {
    return w_.fault(f, target, value);
  }

 private:
  World& w_;
};

}  // namespace sg::sim
