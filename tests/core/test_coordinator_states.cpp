// The coordinator's run state machine, pair by pair: every (state, event,
// radio trust) against a table written out here, first through the pure
// transition function, then through a real Coordinator driven over its
// serial link, checking the reply, the state flags, the comparators of the
// next tick and the estop frames on the radio against the output rule.
#include <doctest/doctest.h>

#include <memory>
#include <string>

#include "sg/coordinator.hpp"
#include "sg/coordinator_state.hpp"
#include "table_builder.hpp"
#include "test_kit.hpp"

using namespace sgtest;
using sg::RadioTrust;
using sg::RunEvent;
using sg::RunState;
using sg::Status;
namespace proto = sg::proto;

namespace {

constexpr RunState kStates[] = {RunState::stopped, RunState::running, RunState::estopped, RunState::distributing,
                                RunState::distributed};
constexpr RunEvent kEvents[] = {RunEvent::start,      RunEvent::stop,        RunEvent::estop,
                                RunEvent::arm,        RunEvent::distribute,  RunEvent::centralize,
                                RunEvent::rows_staged, RunEvent::rows_timeout};
constexpr RadioTrust kTrusts[] = {RadioTrust::ready, RadioTrust::not_provisioned, RadioTrust::epoch_untrusted,
                                  RadioTrust::floors_unknown};
static_assert(sizeof kStates / sizeof kStates[0] == sg::kRunStateCount, "every state is listed");
static_assert(sizeof kEvents / sizeof kEvents[0] == sg::kRunEventCount, "every event is listed");
static_assert(sizeof kTrusts / sizeof kTrusts[0] == sg::kRadioTrustCount, "every trust is listed");

const char* name(RunState s) {
  switch (s) {
    case RunState::stopped: return "stopped";
    case RunState::running: return "running";
    case RunState::estopped: return "estopped";
    case RunState::distributing: return "distributing";
    case RunState::distributed: return "distributed";
  }
  return "?";
}
const char* name(RunEvent e) {
  switch (e) {
    case RunEvent::start: return "start";
    case RunEvent::stop: return "stop";
    case RunEvent::estop: return "estop";
    case RunEvent::arm: return "arm";
    case RunEvent::distribute: return "distribute";
    case RunEvent::centralize: return "centralize";
    case RunEvent::rows_staged: return "rows_staged";
    case RunEvent::rows_timeout: return "rows_timeout";
  }
  return "?";
}

// With a trusted radio; rows in kStates order, columns in kEvents order.
using R = RunState;
//                  start            stop        estop        arm         distribute       centralize  rows_staged     rows_timeout
const RunState kNext[5][8] = {
    /* stopped  */ {R::running, R::stopped, R::estopped, R::stopped, R::stopped, R::stopped, R::stopped, R::stopped},
    /* running  */ {R::running, R::stopped, R::estopped, R::running, R::distributing, R::running, R::running,
                    R::running},
    /* estopped */ {R::estopped, R::estopped, R::estopped, R::stopped, R::estopped, R::estopped, R::estopped,
                    R::estopped},
    /* distrib- */ {R::distributing, R::stopped, R::estopped, R::running, R::distributing, R::running,
                    R::distributed, R::running},
    /* distrib. */ {R::distributed, R::stopped, R::estopped, R::running, R::distributed, R::running, R::distributed,
                    R::distributed},
};

/// distribute is always taken: stopped, the mode is kept for the next start.
Status distribute_refusal(RunState) { return Status::ok; }

/// The refusal of start in each case; every other event but distribute is always taken.
Status start_refusal(RunState s, RadioTrust t) {
  switch (t) {
    case RadioTrust::ready: return s == RunState::estopped ? Status::estop_latched : Status::ok;
    case RadioTrust::not_provisioned: return Status::not_provisioned;
    case RadioTrust::epoch_untrusted:
    case RadioTrust::floors_unknown: return Status::store_error;
  }
  return Status::ok;
}

proto::RunOp op_of(RunEvent e) {
  switch (e) {
    case RunEvent::start: return proto::RunOp::start;
    case RunEvent::stop: return proto::RunOp::stop;
    case RunEvent::estop: return proto::RunOp::estop;
    case RunEvent::arm: return proto::RunOp::arm;
    case RunEvent::distribute: return proto::RunOp::distributed;
    case RunEvent::centralize: return proto::RunOp::centralized;
    case RunEvent::rows_staged:
    case RunEvent::rows_timeout: break;  // the gateway's own events, not the host's
  }
  return proto::RunOp::stop;
}

struct Rig : LoneCoordinator {
  std::unique_ptr<sg::Coordinator> coord;
  uint16_t seq = 1;

  explicit Rig(bool provisioned) {
    if (provisioned) provision(store, 0);
    coord = std::make_unique<sg::Coordinator>(sg::CoordinatorConfig{}, clock, radio, serial, store);
    REQUIRE(coord->begin() == Status::ok);
    // a one-module table whose bases are not 0, so a running law is visible
    const Bytes blob = make_table(1, 0, {900, 1100}, {});
    REQUIRE(upload_table(blob, [this](const auto& m) { return send(m); }) == Status::ok);
    tick();
  }
  /// The status of the request's reply: ok for ack, the nack's status otherwise.
  template <class M>
  Status send(const M& m) {
    send_request(serial, m, seq);
    coord->poll();
    for (const OutFrame& f : drain_frames(serial)) {
      if (f.seq != seq) continue;
      ++seq;
      if (f.msg_id == proto::Ack::kId) return Status::ok;
      proto::Nack n;
      REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &n) == Status::ok);
      return n.status;
    }
    FAIL("no reply");
    return Status::timeout;
  }
  Status event(RunEvent e) {
    proto::RunControl rc;
    rc.op = op_of(e);
    return send(rc);
  }
  void tick() {
    now_us = coord->next_tick_us();
    coord->tick();
    (void)drain_frames(serial);
  }
  /// Module 0 reports the rows of the table staged: the push completes at
  /// the next tick, and at the switch's instant (rows_staged) the
  /// coordinator becomes a gateway.
  void report_staged() {
    tick();  // the push starts at a tick; reports from then on count
    proto::RadioPhase rep;  // the module's answer to its rows: staged, armed
    rep.status = proto::ModuleStatusFlag::armed;
    rep.staged_hash = coord->table_hash();
    radio.hear(seal(rep, 5, report_counter++, 0));
    coord->poll();
    tick();  // the switch is scheduled a few ticks ahead ...
    for (int k = 0; k < 4; ++k) {
      tick();
      coord->poll();  // ... and taken at its instant
    }
  }
  uint32_t report_counter = 1;

  /// Radio frames of the last tick that are estop control frames.
  size_t estop_frames_in_tick() {
    radio.sent.clear();
    tick();
    size_t n = 0;
    for (const Bytes& f : radio.sent) {
      proto::RadioHeader h{};
      const uint8_t* body = nullptr;
      size_t len = 0;
      const sg::Identity id = test_identity(0);
      REQUIRE(sg::radio_open(f.data(), f.size(), id.key, id.network_id, &h, &body, &len) == Status::ok);
      proto::RadioControl c;
      if (h.kind == proto::RadioKind::control && proto::decode(body, len, &c) == Status::ok &&
          c.op == proto::RadioOp::estop) {
        ++n;
      }
    }
    return n;
  }
};

std::string pair_name(RunState s, RunEvent e) { return std::string(name(s)) + " + " + name(e); }

}  // namespace

TEST_CASE("coordinator transition function: every (state, event, radio trust) as the table says") {
  for (size_t i = 0; i < sg::kRunStateCount; ++i) {
    for (size_t j = 0; j < sg::kRunEventCount; ++j) {
      for (RadioTrust t : kTrusts) {
        CAPTURE(pair_name(kStates[i], kEvents[j]));
        CAPTURE(static_cast<int>(t));
        const sg::RunStep step = sg::coordinator_run_next(kStates[i], kEvents[j], t);
        const Status want = kEvents[j] == RunEvent::start        ? start_refusal(kStates[i], t)
                            : kEvents[j] == RunEvent::distribute ? distribute_refusal(kStates[i])
                                                                 : Status::ok;
        CHECK(step.refusal == want);
        CHECK(step.next == (want == Status::ok ? kNext[i][j] : kStates[i]));
        CHECK((step.reason[0] == '\0') == (want == Status::ok));
      }
    }
  }
}

TEST_CASE("coordinator output rule: only running runs the law, only estopped sends estop frames") {
  for (RunState s : kStates) {
    CAPTURE(name(s));
    const sg::RunOutputs o = sg::coordinator_run_outputs(s);
    const bool centrally_running = s == RunState::running || s == RunState::distributing;
    CHECK(o.law == centrally_running);
    CHECK(o.commands == (s != RunState::distributed));
    CHECK(o.gateway == (s == RunState::distributing || s == RunState::distributed));
    CHECK(o.resend_host_arm == (s != RunState::estopped && s != RunState::distributed));
    CHECK(o.arm_by_policy == centrally_running);
    CHECK(o.learner == (s == RunState::running));
    CHECK(o.estop_frames == (s == RunState::estopped));
    const bool runs = centrally_running || s == RunState::distributed;
    const uint8_t want = (runs ? proto::StateFlag::running : 0) |
                         (s == RunState::estopped ? proto::StateFlag::estop : 0);
    CHECK(o.state_flags == want);
  }
}

TEST_CASE("a real coordinator walks every (state, event) pair over serial, with the outputs of its state") {
  for (bool provisioned : {true, false}) {
    for (size_t i = 0; i < sg::kRunStateCount; ++i) {
      for (size_t j = 0; j < sg::kRunEventCount; ++j) {
        const RunState from = kStates[i];
        const RunEvent e = kEvents[j];
        const bool runs_from = from != RunState::stopped && from != RunState::estopped;
        // Without a key the coordinator never runs: those rows do not exist.
        if (!provisioned && runs_from) continue;
        // The push's outcomes are the gateway's own events (walked below).
        if (e == RunEvent::rows_staged || e == RunEvent::rows_timeout) continue;
        CAPTURE(pair_name(from, e));
        CAPTURE(provisioned);
        Rig r(provisioned);
        if (runs_from) REQUIRE(r.event(RunEvent::start) == Status::ok);
        if (from == RunState::distributing || from == RunState::distributed) {
          REQUIRE(r.event(RunEvent::distribute) == Status::ok);
        }
        if (from == RunState::distributed) r.report_staged();
        if (from == RunState::estopped) REQUIRE(r.event(RunEvent::estop) == Status::ok);
        REQUIRE(r.coord->run_state() == from);

        const RadioTrust trust = provisioned ? RadioTrust::ready : RadioTrust::not_provisioned;
        const Status want = e == RunEvent::start        ? start_refusal(from, trust)
                            : e == RunEvent::distribute ? distribute_refusal(from)
                                                        : Status::ok;
        CHECK(r.event(e) == want);
        const RunState to = want == Status::ok ? kNext[i][j] : from;
        CHECK(r.coord->run_state() == to);
        CHECK(r.coord->running() == (to != RunState::stopped && to != RunState::estopped));
        CHECK(r.coord->estopped() == (to == RunState::estopped));

        // Outputs of the next tick.
        const size_t estops = r.estop_frames_in_tick();
        const sg::RunOutputs o = sg::coordinator_run_outputs(to);
        CHECK((r.coord->state_flags() & (proto::StateFlag::running | proto::StateFlag::estop)) == o.state_flags);
        CHECK((estops > 0) == (o.estop_frames && provisioned));
        const bool law = r.coord->comparator(0) == 900 && r.coord->comparator(1) == 1100;
        const bool zero = r.coord->comparator(0) == 0 && r.coord->comparator(1) == 0;
        CHECK((o.law ? law : zero));
        const bool latch_written = from == RunState::estopped || to == RunState::estopped;
        CHECK(has_record(r.store, sg::StoreKey::estop) == latch_written);
        if (has_record(r.store, sg::StoreKey::estop)) {
          CHECK(stored_u32(r.store, sg::StoreKey::estop) == (to == RunState::estopped ? 1u : 0u));
        }
      }
    }
  }
}

TEST_CASE("arm rule: every module status, pending host arm and fail-safe age in every state") {
  using MF = proto::ModuleStatusFlag;
  const uint8_t statuses[] = {0, MF::armed, MF::failsafe, MF::estop, MF::armed | MF::estop};
  const uint32_t max_ms = 500;
  for (RunState s : kStates) {
    const sg::RunOutputs o = sg::coordinator_run_outputs(s);
    for (uint8_t st : statuses) {
      for (bool pending : {false, true}) {
        for (uint64_t age_us : {uint64_t{0}, uint64_t{500000}, uint64_t{500001}}) {
          CAPTURE(name(s));
          CAPTURE(static_cast<int>(st));
          CAPTURE(pending);
          CAPTURE(age_us);
          const bool plain_armed = st == MF::armed;
          bool want = false;
          // A gateway arms nobody: an arm returns a module to centralized mode.
          const bool central = s == RunState::running || s == RunState::distributing;
          if (plain_armed) want = false;                                 // it moves already
          else if (pending) want = s != RunState::estopped && s != RunState::distributed;  // the host asked
          else if (st & MF::estop) want = false;                         // never on its own
          else if (st & MF::failsafe) want = central && age_us <= 500000;
          else want = central;                                           // booted: joins
          CHECK(sg::coordinator_sends_arm(o, {st, pending, age_us}, max_ms) == want);
          // Policy 0: no fail-safe is ever forgiven, whatever its age.
          if (!pending && (st & MF::failsafe)) CHECK_FALSE(sg::coordinator_sends_arm(o, {st, pending, 0}, 0));
        }
      }
    }
  }
}

TEST_CASE("the mode chosen while stopped is the one a start enters; stop keeps it, centralized clears it") {
  Rig r(true);
  REQUIRE(r.coord->start_mode() == proto::NetMode::centralized);
  CHECK(r.event(RunEvent::distribute) == Status::ok);
  CHECK(r.coord->run_state() == RunState::stopped);
  CHECK(r.coord->start_mode() == proto::NetMode::distributed);
  CHECK(r.event(RunEvent::start) == Status::ok);
  CHECK(r.coord->run_state() == RunState::distributing);
  CHECK(r.event(RunEvent::stop) == Status::ok);
  CHECK(r.coord->run_state() == RunState::stopped);
  CHECK(r.event(RunEvent::start) == Status::ok);
  CHECK(r.coord->run_state() == RunState::distributing);
  CHECK(r.event(RunEvent::centralize) == Status::ok);
  CHECK(r.coord->run_state() == RunState::running);
  CHECK(r.coord->start_mode() == proto::NetMode::centralized);
  CHECK(r.event(RunEvent::stop) == Status::ok);
  CHECK(r.event(RunEvent::start) == Status::ok);
  CHECK(r.coord->run_state() == RunState::running);
}
