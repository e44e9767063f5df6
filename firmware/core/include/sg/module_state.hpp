// The module's state machine as data: one state, the events that move it,
// one transition function and the output rule, all pure so that a test can
// walk every (state, event) pair. Module (module.cpp) feeds it the events it
// reads from verified radio frames and its fail-safe timer, and drives the
// legs from module_outputs() of the state it is in.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sg {

enum class ModuleState : uint8_t {
  disarmed,              ///< after boot: legs at 0, reporting, waits for an arm
  armed,                 ///< legs follow the coordinator's commands (0 until the first one)
  failsafe,              ///< the coordinator went quiet: legs at 0 until an arm
  estop,                 ///< emergency stop, latched on flash: legs at 0 until an arm
  deactivated,           ///< the paper's unit deactivation: legs at the base comparators, silent
  deactivated_disarmed,  ///< deactivated before it was armed: legs at 0, silent
  deactivated_failsafe,  ///< went quiet while deactivated: legs at 0, silent
  deactivated_estop,     ///< stopped while deactivated: legs at 0, silent, latched
  distributed,           ///< armed in distributed mode: legs run the law of its own rows, phase reports
};
inline constexpr size_t kModuleStateCount = 9;

enum class ModuleEvent : uint8_t {
  arm,           ///< control frame `arm` for us or for all
  estop,         ///< control frame `estop`, or the estop bit in a command's or heartbeat's state
  deactivate,    ///< control frame `deactivate` (carries the base comparators)
  reactivate,    ///< control frame `reactivate`
  command,       ///< a command frame that carries our comparators
  link_timeout,  ///< no valid coordinator frame (distributed: no in-neighbour's phase report) for the hold time
  go_distributed,  ///< a table switch into distributed mode reached its instant, with the rows staged
  go_centralized,  ///< a table switch back into centralized mode reached its instant
};
inline constexpr size_t kModuleEventCount = 8;

/// The next state. Events a state does not act on leave it unchanged.
ModuleState module_next(ModuleState s, ModuleEvent e);

/// What the legs run at.
enum class LegDrive : uint8_t {
  stopped,  ///< comparator 0
  command,  ///< the comparators of the last command (0 until one arrived)
  base,     ///< the base comparators of the deactivate frame
  own_law,  ///< the comparators of the module's own tick of the law (distributed mode)
};

/// Everything the state decides, so that no caller weighs flags against each other.
struct ModuleOutputs {
  LegDrive legs;
  bool reports;        ///< sends angle reports (a deactivated module is silent)
  bool phase_reports;  ///< the reports are phase reports, sent on the module's own tick
  bool takes_command;  ///< a command's comparators are stored
  bool watchdog;       ///< the fail-safe timer can trip in this state
  uint8_t status;      ///< proto::ModuleStatusFlag bits armed / failsafe / estop
};
ModuleOutputs module_outputs(ModuleState s);

/// Whether the state is one of the deactivated ones.
bool module_deactivated(ModuleState s);
/// Whether the emergency stop is latched in this state.
bool module_estopped(ModuleState s);

}  // namespace sg
