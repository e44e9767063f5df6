// The module's state machine, pair by pair: every (state, event) against a
// table written out here by hand, first through the pure transition
// function, then through a real Module fed real radio frames, checking the
// legs, the reports, the status flags and the estop latch against the
// output rule of the state it lands in.
#include <doctest/doctest.h>

#include <memory>
#include <string>
#include <vector>

#include "sg/module.hpp"
#include "sg/module_state.hpp"
#include "test_kit.hpp"

using namespace sgtest;
using sg::LegDrive;
using sg::ModuleEvent;
using sg::ModuleState;
using sg::proto::RadioOp;

namespace {

constexpr ModuleState kStates[] = {
    ModuleState::disarmed,    ModuleState::armed,
    ModuleState::failsafe,    ModuleState::estop,
    ModuleState::deactivated, ModuleState::deactivated_disarmed,
    ModuleState::deactivated_failsafe, ModuleState::deactivated_estop,
    ModuleState::distributed,
};
constexpr ModuleEvent kEvents[] = {ModuleEvent::arm,          ModuleEvent::estop,          ModuleEvent::deactivate,
                                   ModuleEvent::reactivate,   ModuleEvent::command,        ModuleEvent::link_timeout,
                                   ModuleEvent::go_distributed, ModuleEvent::go_centralized};
static_assert(sizeof kStates / sizeof kStates[0] == sg::kModuleStateCount, "every state is listed");
static_assert(sizeof kEvents / sizeof kEvents[0] == sg::kModuleEventCount, "every event is listed");

const char* name(ModuleState s) {
  switch (s) {
    case ModuleState::disarmed: return "disarmed";
    case ModuleState::armed: return "armed";
    case ModuleState::failsafe: return "failsafe";
    case ModuleState::estop: return "estop";
    case ModuleState::deactivated: return "deactivated";
    case ModuleState::deactivated_disarmed: return "deactivated_disarmed";
    case ModuleState::deactivated_failsafe: return "deactivated_failsafe";
    case ModuleState::deactivated_estop: return "deactivated_estop";
    case ModuleState::distributed: return "distributed";
  }
  return "?";
}
const char* name(ModuleEvent e) {
  switch (e) {
    case ModuleEvent::arm: return "arm";
    case ModuleEvent::estop: return "estop";
    case ModuleEvent::deactivate: return "deactivate";
    case ModuleEvent::reactivate: return "reactivate";
    case ModuleEvent::command: return "command";
    case ModuleEvent::link_timeout: return "link_timeout";
    case ModuleEvent::go_distributed: return "go_distributed";
    case ModuleEvent::go_centralized: return "go_centralized";
  }
  return "?";
}

// Expected next state, rows in kStates order, columns in kEvents order:
//                       arm       estop     deactivate  reactivate  command   link_timeout  go_distributed go_centralized
using S = ModuleState;
const ModuleState kExpected[9][8] = {
    /* disarmed */ {S::armed, S::estop, S::deactivated_disarmed, S::disarmed, S::disarmed, S::disarmed, S::disarmed,
                    S::disarmed},
    /* armed    */ {S::armed, S::estop, S::deactivated, S::armed, S::armed, S::failsafe, S::distributed, S::armed},
    /* failsafe */ {S::armed, S::estop, S::deactivated_failsafe, S::failsafe, S::failsafe, S::failsafe, S::failsafe,
                    S::failsafe},
    /* estop    */ {S::armed, S::estop, S::deactivated_estop, S::estop, S::estop, S::estop, S::estop, S::estop},
    /* deact    */ {S::deactivated, S::deactivated_estop, S::deactivated, S::armed, S::deactivated,
                    S::deactivated_failsafe, S::deactivated, S::deactivated},
    /* deact_dis*/ {S::deactivated_disarmed, S::deactivated_estop, S::deactivated_disarmed, S::disarmed,
                    S::deactivated_disarmed, S::deactivated_failsafe, S::deactivated_disarmed, S::deactivated_disarmed},
    /* deact_fs */ {S::deactivated_failsafe, S::deactivated_estop, S::deactivated_failsafe, S::failsafe,
                    S::deactivated_failsafe, S::deactivated_failsafe, S::deactivated_failsafe, S::deactivated_failsafe},
    /* deact_es */ {S::deactivated_estop, S::deactivated_estop, S::deactivated_estop, S::estop, S::deactivated_estop,
                    S::deactivated_estop, S::deactivated_estop, S::deactivated_estop},
    /* distrib  */ {S::distributed, S::estop, S::deactivated, S::distributed, S::distributed, S::failsafe,
                    S::distributed, S::armed},
};

constexpr uint16_t kBaseL = 700, kBaseR = 800;  // bases of every deactivate frame here
constexpr uint16_t kCmdL = 900, kCmdR = 1100;   // comparators of every command frame here
constexpr uint16_t kOwnL = 600, kOwnR = 650;    // bases of the rows of every go_distributed here
constexpr uint32_t kRowsHash = 0x5EED1234u;

struct Rig : LoneModule {
  std::unique_ptr<sg::Module> mod;
  uint32_t counter = 1;

  Rig() {
    provision(store, 3);
    // Comparators the module did not write: a state that stops the legs must
    // be seen driving them to 0, not merely leaving the power-on 0 alone.
    REQUIRE(pwm.set_comparator(sg::Side::left, static_cast<uint16_t>(sg::proto::kTop)) == sg::Status::ok);
    REQUIRE(pwm.set_comparator(sg::Side::right, static_cast<uint16_t>(sg::proto::kTop)) == sg::Status::ok);
    mod = std::make_unique<sg::Module>(sg::ModuleConfig{}, clock, pwm, enc, radio, store);
    REQUIRE(mod->begin() == sg::Status::ok);
  }
  template <class M>
  void deliver(const M& m) {
    radio.hear(seal(m, 7, counter++));
    mod->poll();
  }
  void control(RadioOp op) {
    sg::proto::RadioControl c;
    c.op = op;
    c.target = 3;
    c.base_left = kBaseL;
    c.base_right = kBaseR;
    deliver(c);
  }
  void apply(ModuleEvent e) {
    switch (e) {
      case ModuleEvent::arm: control(RadioOp::arm); break;
      case ModuleEvent::estop: control(RadioOp::estop); break;
      case ModuleEvent::deactivate: control(RadioOp::deactivate); break;
      case ModuleEvent::reactivate: control(RadioOp::reactivate); break;
      case ModuleEvent::command: {
        sg::proto::RadioCommand c;
        c.tick = 1;
        c.period_us = 75000;
        c.state = sg::proto::StateFlag::running;
        c.first = 6;  // module 3 = nodes 6 and 7
        c.cmp.size = 2;
        c.cmp.data[0] = kCmdL;
        c.cmp.data[1] = kCmdR;
        deliver(c);
        break;
      }
      case ModuleEvent::link_timeout:
        // silence past the longest hold time; update() runs every millisecond
        for (int i = 0; i < 500; ++i) {
          now_us += 1000;
          mod->update();
        }
        break;
      case ModuleEvent::go_distributed: {
        // Module 3's rows of a 4-module table (one edge into each leg, from
        // module 2), then a switch into distributed mode 2 ms ahead.
        sg::ModuleRows rows;
        rows.table_hash = kRowsHash;
        rows.module = 3;
        rows.modules = 4;
        rows.tick_period_us = 75000;
        rows.base[0] = kOwnL;
        rows.base[1] = kOwnR;
        rows.src[0] = 4;
        rows.weight[0] = 50.0f;
        rows.src[1] = 5;
        rows.weight[1] = -50.0f;
        rows.row_begin[0] = 0;
        rows.row_begin[1] = 1;
        rows.row_begin[2] = 2;
        sg::proto::RadioRows part;
        sg::rows_part(rows, 0, &part);
        deliver(part);
        switch_to(sg::proto::NetMode::distributed);
        break;
      }
      case ModuleEvent::go_centralized: switch_to(sg::proto::NetMode::centralized); break;
    }
    mod->update();
  }
  void switch_to(sg::proto::NetMode mode) {
    sg::proto::RadioTableSwitch sw;
    sw.op = sg::proto::SwitchOp::commit;
    sw.table_hash = kRowsHash;
    sw.mode = mode;
    sw.delay_us = 2000;
    deliver(sw);
    for (int i = 0; i < 3; ++i) {
      now_us += 1000;
      mod->update();
    }
  }
};

/// The events that lead from boot (disarmed) to each state.
std::vector<ModuleEvent> path_to(ModuleState s) {
  using E = ModuleEvent;
  switch (s) {
    case S::disarmed: return {};
    case S::armed: return {E::arm};
    case S::failsafe: return {E::arm, E::link_timeout};
    case S::estop: return {E::estop};
    case S::deactivated: return {E::arm, E::deactivate};
    case S::deactivated_disarmed: return {E::deactivate};
    case S::deactivated_failsafe: return {E::deactivate, E::link_timeout};
    case S::deactivated_estop: return {E::deactivate, E::estop};
    case S::distributed: return {E::arm, E::go_distributed};
  }
  return {};
}

}  // namespace

TEST_CASE("module transition function: every (state, event) pair gives the state of the table") {
  for (size_t i = 0; i < sg::kModuleStateCount; ++i) {
    for (size_t j = 0; j < sg::kModuleEventCount; ++j) {
      CAPTURE(std::string(name(kStates[i])) + " + " + name(kEvents[j]));
      CHECK(sg::module_next(kStates[i], kEvents[j]) == kExpected[i][j]);
    }
  }
}

TEST_CASE("module output rule: legs move only when armed or deactivated, a deactivated module is silent") {
  for (ModuleState s : kStates) {
    CAPTURE(name(s));
    const sg::ModuleOutputs o = sg::module_outputs(s);
    const bool deact = sg::module_deactivated(s);
    CHECK(o.legs == (s == S::armed         ? LegDrive::command
                     : s == S::deactivated ? LegDrive::base
                     : s == S::distributed ? LegDrive::own_law
                                           : LegDrive::stopped));
    CHECK(o.reports == !deact);
    CHECK(o.phase_reports == (s == S::distributed));
    CHECK(o.takes_command == (s == S::armed));
    CHECK(o.watchdog == (s == S::armed || s == S::deactivated || s == S::deactivated_disarmed || s == S::distributed));
    namespace F = sg::proto;
    const uint8_t want = (s == S::armed || s == S::deactivated || s == S::distributed ? F::ModuleStatusFlag::armed : 0) |
                         (s == S::distributed ? F::ModuleStatusFlag::distributed : 0) |
                         (s == S::failsafe || s == S::deactivated_failsafe ? F::ModuleStatusFlag::failsafe : 0) |
                         (s == S::estop || s == S::deactivated_estop ? F::ModuleStatusFlag::estop : 0);
    CHECK(o.status == want);
    CHECK(sg::module_estopped(s) == (s == S::estop || s == S::deactivated_estop));
  }
}

TEST_CASE("a real module walks every (state, event) pair as the table says, with the outputs of its state") {
  for (size_t i = 0; i < sg::kModuleStateCount; ++i) {
    for (size_t j = 0; j < sg::kModuleEventCount; ++j) {
      const ModuleState from = kStates[i];
      const ModuleEvent e = kEvents[j];
      CAPTURE(std::string(name(from)) + " + " + name(e));
      Rig r;
      for (ModuleEvent step : path_to(from)) r.apply(step);
      REQUIRE(r.mod->state() == from);
      const uint16_t before[2] = {r.pwm.comparator(sg::Side::left), r.pwm.comparator(sg::Side::right)};

      r.apply(e);
      const ModuleState to = kExpected[i][j];
      CHECK(r.mod->state() == to);

      // Legs: the output rule of the new state, with the comparators the
      // events delivered (a fresh arm starts from 0 until the next command).
      uint16_t want[2] = {0, 0};
      switch (sg::module_outputs(to).legs) {
        case LegDrive::stopped: break;
        case LegDrive::base: want[0] = kBaseL; want[1] = kBaseR; break;
        case LegDrive::own_law:
          // No neighbour heard: the sources pull on nobody and the law gives the bases.
          want[0] = kOwnL;
          want[1] = kOwnR;
          break;
        case LegDrive::command:
          if (e == ModuleEvent::command) {
            want[0] = kCmdL;
            want[1] = kCmdR;
          } else if (e == ModuleEvent::reactivate && from == S::deactivated) {
            want[0] = kBaseL;  // rejoins at the bases, held like a command
            want[1] = kBaseR;
          } else if (from == S::armed) {
            want[0] = before[0];
            want[1] = before[1];
          }
          break;
      }
      CHECK(r.pwm.comparator(sg::Side::left) == want[0]);
      CHECK(r.pwm.comparator(sg::Side::right) == want[1]);
      CHECK((r.mod->status_flags() & 0x17) == sg::module_outputs(to).status);
      CHECK(r.mod->deactivated() == sg::module_deactivated(to));

      // The latch on flash follows the state.
      uint32_t latched = 0;
      const bool has = sg::load_u32(r.store, sg::StoreKey::estop, &latched) == sg::Status::ok;
      CHECK((has && latched != 0) == sg::module_estopped(to));

      // Reports: sent at the report period (distributed: the own tick) unless the state is silent.
      const size_t sent = r.radio.sent.size();
      for (int k = 0; k < 80; ++k) {
        r.now_us += 1000;
        r.mod->update();
      }
      CHECK((r.radio.sent.size() > sent) == sg::module_outputs(r.mod->state()).reports);
    }
  }
}
