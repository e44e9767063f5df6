// The coordinator's run state machine as data: one state, the host's
// run_control requests as events, one transition function and the output
// rule, all pure so that a test can walk every (state, event) pair.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/proto/status.hpp"

namespace sg {

enum class RunState : uint8_t {
  stopped,   ///< legs commanded to 0, modules kept alive by heartbeats or zero commands
  running,   ///< the law runs every tick and its comparators go out
  estopped,  ///< emergency stop latched on flash; estop frames go out every tick
  /// Running centrally while every module is sent its rows, and on until the
  /// instant of the switch into distributed mode that follows once all of
  /// them report the rows staged (rows_staged is that instant).
  distributing,
  /// Distributed mode: the modules run the law; the coordinator is a gateway
  /// (no commands; telemetry relayed from the phase reports it hears).
  distributed,
};
inline constexpr size_t kRunStateCount = 5;

/// The host's run_control operations, and the two outcomes of a push of
/// rows: every module staged them (a switch is scheduled), or the push ran
/// out of time (aborted everywhere).
enum class RunEvent : uint8_t { start, stop, estop, arm, distribute, centralize, rows_staged, rows_timeout };
inline constexpr size_t kRunEventCount = 8;

/// Whether the radio may be used (RadioSession): start is refused otherwise,
/// each reason with its own status and text.
enum class RadioTrust : uint8_t { ready, not_provisioned, epoch_untrusted, floors_unknown };
inline constexpr size_t kRadioTrustCount = 4;

struct RunStep {
  RunState next;
  Status refusal;      ///< ok when the event was taken (next is then the new state)
  const char* reason;  ///< static text for the nack ("" when taken)
};

/// The next state for an event. A refused event leaves the state unchanged.
/// Every event but start is always taken: stop and estop must always work,
/// and arm is how an estop is cleared (it leaves a running collective running).
RunStep coordinator_run_next(RunState s, RunEvent e, RadioTrust trust);

/// What the state decides every tick.
struct RunOutputs {
  bool law;           ///< comparators come from the law (else every node gets 0)
  bool commands;      ///< command frames go out every tick (not in distributed mode)
  bool gateway;       ///< rows are pushed, phase reports relayed as telemetry
  bool estop_frames;  ///< an estop control frame is broadcast every tick
  /// The host's last arm is sent again to a module that still reports not
  /// armed: one burst can miss a module on a lossy radio, and the host asked.
  bool resend_host_arm;
  /// The coordinator may arm on its own: a module that boots into the running
  /// collective, and one back from a fail-safe short enough for the host's
  /// re-arm policy. Never a module that reports an estop.
  bool arm_by_policy;
  bool learner;       ///< the edge learner may step
  uint8_t state_flags;  ///< proto::StateFlag running / estop bits
};
RunOutputs coordinator_run_outputs(RunState s);

/// What the coordinator knows about one module when its report arrives.
struct ArmFacts {
  uint8_t status;            ///< proto::ModuleStatusFlag bits of the report
  bool host_arm_pending;     ///< the host armed and the module has not reported armed since
  uint64_t failsafe_for_us;  ///< since its last report before it fell silent or into fail-safe
};

/// Whether the coordinator sends arm to a module that just reported. The host
/// decides after a fail-safe (unless max_failsafe_ms, its policy, forgives a
/// short one) and always after an estop: a jammer that forces the fail-safe
/// must not also get the collective restarted, and a latched stop is lifted
/// only by a person's arm.
bool coordinator_sends_arm(const RunOutputs& out, const ArmFacts& f, uint32_t max_failsafe_ms);

}  // namespace sg
