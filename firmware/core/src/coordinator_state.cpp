// The coordinator's run transition function and output rule.
#include "sg/coordinator_state.hpp"

#include "sg/proto/messages.hpp"

namespace sg {

RunStep coordinator_run_next(RunState s, RunEvent e, RadioTrust trust) {
  using S = RunState;
  switch (e) {
    case RunEvent::start:
      // The radio's trust is checked before the latch: the host learns the
      // problem that has to be fixed first.
      switch (trust) {
        case RadioTrust::ready: break;
        case RadioTrust::not_provisioned:
          return {s, Status::not_provisioned, "no network key: provision first"};
        case RadioTrust::epoch_untrusted:
          return {s, Status::store_error, "radio epoch not trusted: radio off (see log)"};
        case RadioTrust::floors_unknown:
          return {s, Status::store_error, "replay floors corrupt: radio off (see log)"};
      }
      if (s == S::estopped) return {s, Status::estop_latched, "emergency stop latched: arm first"};
      if (s == S::distributing || s == S::distributed) return {s, Status::ok, ""};  // running already
      return {S::running, Status::ok, ""};
    // Stop, estop and arm always end distributed mode: the collective is
    // stopped, or re-armed, under the coordinator.
    case RunEvent::stop: return {s == S::estopped ? S::estopped : S::stopped, Status::ok, ""};
    case RunEvent::estop: return {S::estopped, Status::ok, ""};
    case RunEvent::arm: return {s == S::stopped || s == S::estopped ? S::stopped : S::running, Status::ok, ""};
    // Stopped or stopped hard, the mode is remembered for the next start
    // (Coordinator), and nothing moves.
    case RunEvent::distribute: return {s == S::running ? S::distributing : s, Status::ok, ""};
    case RunEvent::centralize:
      return {s == S::distributing || s == S::distributed ? S::running : s, Status::ok, ""};
    case RunEvent::rows_staged: return {s == S::distributing ? S::distributed : s, Status::ok, ""};
    case RunEvent::rows_timeout: return {s == S::distributing ? S::running : s, Status::ok, ""};
  }
  return {s, Status::bad_field, "no such run operation"};
}

RunOutputs coordinator_run_outputs(RunState s) {
  using F = proto::StateFlag;
  switch (s) {
    // law, commands, gateway, estop_frames, resend_host_arm, arm_by_policy, learner, flags
    case RunState::stopped: return {false, true, false, false, true, false, false, 0};
    case RunState::running: return {true, true, false, false, true, true, true, F::running};
    case RunState::estopped: return {false, true, false, true, false, false, false, F::estop};
    case RunState::distributing: return {true, true, true, false, true, true, false, F::running};
    // The learner stays off in distributed mode (it would need the gateway in the loop).
    case RunState::distributed: return {false, false, true, false, false, false, false, F::running};
  }
  return {false, true, false, false, false, false, false, 0};
}

bool coordinator_sends_arm(const RunOutputs& out, const ArmFacts& f, uint32_t max_failsafe_ms) {
  using F = proto::ModuleStatusFlag;
  const bool estop = (f.status & F::estop) != 0;
  const bool failsafe = (f.status & F::failsafe) != 0;
  if ((f.status & F::armed) != 0 && !estop && !failsafe) return false;  // it moves already
  if (f.host_arm_pending) return out.resend_host_arm;
  if (estop) return false;
  if (failsafe) {
    return out.arm_by_policy && max_failsafe_ms != 0 &&
           f.failsafe_for_us <= static_cast<uint64_t>(max_failsafe_ms) * 1000u;
  }
  // Disarmed: it booted. Nothing stopped it, so it joins a running collective.
  return out.arm_by_policy;
}

}  // namespace sg
