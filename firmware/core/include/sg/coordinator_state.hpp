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
};
inline constexpr size_t kRunStateCount = 3;

enum class RunEvent : uint8_t { start, stop, estop, arm };
inline constexpr size_t kRunEventCount = 4;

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
  bool estop_frames;  ///< an estop control frame is broadcast every tick
  bool rearm;         ///< modules that report not armed (or stopped) are sent arm
  bool learner;       ///< the edge learner may step
  uint8_t state_flags;  ///< proto::StateFlag running / estop bits
};
RunOutputs coordinator_run_outputs(RunState s);

}  // namespace sg
