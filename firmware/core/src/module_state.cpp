// The module's transition function and output rule (see module_state.hpp).
//
// Why the table looks as it does:
//  - Only arm leaves failsafe and estop, and only from a non-deactivated
//    state: a deactivated unit acts on nothing but reactivate and estop.
//  - Estop is honoured in every state, deactivated or not (a deliberate
//    departure from the paper's deactivation: a stop must always stop), and
//    it outranks the fail-safe: a stopped module waits for an arm either way,
//    and reports the stop, the stronger of the two reasons.
//  - The fail-safe watches every state in which the legs may move or could
//    be set moving without an arm (armed, and deactivated before or after it).
//  - Distributed mode is entered only from armed (a module that was never
//    armed, or is stopped, stays stopped whatever the gateway switches) and
//    is left by every stop (estop, fail-safe) into the centralized states, so
//    an arm always brings the collective back under the coordinator first.
//    Deactivation is a centralized-mode operation (the gateway refuses it in
//    distributed mode); a module that still hears one leaves the law for its
//    bases as an armed one would.
#include "sg/module_state.hpp"

#include "sg/proto/messages.hpp"

namespace sg {

ModuleState module_next(ModuleState s, ModuleEvent e) {
  using S = ModuleState;
  using E = ModuleEvent;
  switch (s) {
    case S::disarmed:
      switch (e) {
        case E::arm: return S::armed;
        case E::estop: return S::estop;
        case E::deactivate: return S::deactivated_disarmed;
        default: return s;
      }
    case S::armed:
      switch (e) {
        case E::estop: return S::estop;
        case E::deactivate: return S::deactivated;
        case E::link_timeout: return S::failsafe;
        case E::go_distributed: return S::distributed;
        default: return s;  // arm again, reactivate, command, go_centralized: stays armed
      }
    case S::distributed:
      switch (e) {
        case E::estop: return S::estop;
        case E::deactivate: return S::deactivated;
        case E::link_timeout: return S::failsafe;
        case E::go_centralized: return S::armed;
        default: return s;  // arm, reactivate, a command (not in the loop now), go_distributed again
      }
    case S::failsafe:
      switch (e) {
        case E::arm: return S::armed;
        case E::estop: return S::estop;
        case E::deactivate: return S::deactivated_failsafe;
        default: return s;
      }
    case S::estop:
      switch (e) {
        case E::arm: return S::armed;
        case E::deactivate: return S::deactivated_estop;
        default: return s;
      }
    case S::deactivated:
      switch (e) {
        case E::estop: return S::deactivated_estop;
        case E::reactivate: return S::armed;  // rejoins at the base comparators, see Module
        case E::link_timeout: return S::deactivated_failsafe;
        default: return s;
      }
    case S::deactivated_disarmed:
      switch (e) {
        case E::estop: return S::deactivated_estop;
        case E::reactivate: return S::disarmed;
        case E::link_timeout: return S::deactivated_failsafe;
        default: return s;
      }
    case S::deactivated_failsafe:
      switch (e) {
        case E::estop: return S::deactivated_estop;
        case E::reactivate: return S::failsafe;
        default: return s;
      }
    case S::deactivated_estop:
      switch (e) {
        case E::reactivate: return S::estop;
        default: return s;
      }
  }
  return s;
}

ModuleOutputs module_outputs(ModuleState s) {
  using S = ModuleState;
  using F = proto::ModuleStatusFlag;
  switch (s) {
    case S::disarmed: return {LegDrive::stopped, true, false, false, false, 0};
    case S::armed: return {LegDrive::command, true, false, true, true, F::armed};
    case S::failsafe: return {LegDrive::stopped, true, false, false, false, F::failsafe};
    case S::estop: return {LegDrive::stopped, true, false, false, false, F::estop};
    case S::deactivated: return {LegDrive::base, false, false, false, true, F::armed};
    case S::deactivated_disarmed: return {LegDrive::stopped, false, false, false, true, 0};
    case S::deactivated_failsafe: return {LegDrive::stopped, false, false, false, false, F::failsafe};
    case S::deactivated_estop: return {LegDrive::stopped, false, false, false, false, F::estop};
    case S::distributed:
      return {LegDrive::own_law, true, true, false, true, static_cast<uint8_t>(F::armed | F::distributed)};
  }
  return {LegDrive::stopped, false, false, false, false, 0};
}

bool module_deactivated(ModuleState s) {
  return s == ModuleState::deactivated || s == ModuleState::deactivated_disarmed ||
         s == ModuleState::deactivated_failsafe || s == ModuleState::deactivated_estop;
}

bool module_estopped(ModuleState s) { return s == ModuleState::estop || s == ModuleState::deactivated_estop; }

}  // namespace sg
