// Coordinator: start-up, the control tick and the emergency stop. Serial
// requests live in coordinator_serial.cpp, tables in coordinator_table.cpp,
// radio traffic in coordinator_radio.cpp.
#include "sg/coordinator.hpp"

#include "sg/bytes.hpp"
#include "sg/fast_math.hpp"

namespace sg {

Coordinator::Coordinator(const CoordinatorConfig& cfg, Clock& clock, Radio& radio, SerialLink& serial, Store& store,
                         SimHooks* sim)
    : cfg_(cfg),
      clock_(clock),
      radio_(radio),
      serial_(serial),
      store_(store),
      sim_(sim),
      session_(store, stats_) {
  start_mode_ = cfg_.start_mode;
  ticks_.period_us = cfg_.tick_period_us;
  if (ticks_.period_us < proto::kTickMinUs || ticks_.period_us > proto::kTickMaxUs) {
    ticks_.period_us = proto::kTickDefaultUs;
  }
  table_.clear();
}

Status Coordinator::begin() {
  // Every problem found here is reported as a log event and answered with the
  // safe choice: no radio without a trustworthy identity and epoch, a latched
  // stop when the stop record is unreadable, no calibration when it is corrupt.
  Status result = Status::ok;
  if (law_.set_arithmetic(cfg_.law) != Status::ok) {
    send_log(proto::LogLevel::warning, "integer law not in this build: the float law runs");
  }
  if (law_.set_compare(cfg_.compare_laws) != Status::ok) {
    send_log(proto::LogLevel::warning, "law comparison needs the integer law: not in this build");
  }
  law_.prepare(table_, learner_);
  const Status id = session_.load_identity();
  if (id == Status::not_found) send_log(proto::LogLevel::info, "not provisioned: radio off until provisioned");
  if (id != Status::ok && id != Status::not_found) {
    result = Status::store_error;
    send_log(proto::LogLevel::error, "identity record corrupt: radio off, provision again");
  }

  uint32_t latched = 0;
  const Status es = load_u32(store_, StoreKey::estop, &latched);
  run_ = (es == Status::ok && latched != 0) || es == Status::store_error ? RunState::estopped : RunState::stopped;
  if (es == Status::store_error) {
    // cannot tell whether a stop was latched: assume it was
    result = Status::store_error;
    send_log(proto::LogLevel::error, "estop record corrupt: emergency stop latched, arm to clear");
  }

  if (calib_.load(store_) != Status::ok) send_log(proto::LogLevel::warning, "calibration record corrupt: every curve cleared");

  if (session_.load_floors() != Status::ok) {
    result = Status::store_error;
    send_log(proto::LogLevel::error, "module epoch record corrupt: radio off until provisioned with a new key");
  }
  switch (session_.start_boot_epoch(cfg_.first_counter)) {
    case BootEpoch::fresh: break;
    case BootEpoch::record_corrupt:
      result = Status::store_error;
      send_log(proto::LogLevel::error, "boot epoch record corrupt: radio off until provisioned with a new key");
      break;
    case BootEpoch::not_saved:
      result = Status::store_error;
      send_log(proto::LogLevel::error, "boot epoch not saved: radio off this boot");
      break;
  }
  // The radio stays silent without an identity, a persisted fresh epoch and
  // the replay floors (RadioSession::seal, drain_radio): an epoch that may
  // repeat or unknown floors would let recordings be replayed.

  ticks_.next_us = clock_.now_us();
  if (run_ == RunState::estopped) start_burst(proto::RadioOp::estop, kBroadcastId, 0, 0);
  return result;
}

uint8_t Coordinator::state_flags() const {
  uint8_t f = coordinator_run_outputs(run_).state_flags;
  if (learner_.running()) f |= proto::StateFlag::learner;
  if (tables_.pending()) f |= proto::StateFlag::table_pending;
  if (learner_.locked()) f |= proto::StateFlag::locked;
  if (run_ == RunState::distributed) f |= proto::StateFlag::distributed;
  return f;
}

RadioTrust Coordinator::radio_trust() const {
  if (!session_.provisioned()) return RadioTrust::not_provisioned;
  if (!session_.epoch_persisted()) return RadioTrust::epoch_untrusted;
  if (!session_.floors_known()) return RadioTrust::floors_unknown;
  return RadioTrust::ready;
}

void Coordinator::poll() {
  // Serial first: a host's estop must not wait behind radio traffic.
  serve_host();
  drain_radio();
  run_bursts(clock_.now_us());
  run_switch(clock_.now_us());
}

RequestResult Coordinator::run_control(proto::RunOp op) {
  RunEvent e = RunEvent::stop;
  switch (op) {
    case proto::RunOp::start: e = RunEvent::start; break;
    case proto::RunOp::stop: e = RunEvent::stop; break;
    case proto::RunOp::estop: e = RunEvent::estop; break;
    case proto::RunOp::arm: e = RunEvent::arm; break;
    case proto::RunOp::distributed: e = RunEvent::distribute; break;
    case proto::RunOp::centralized: e = RunEvent::centralize; break;
  }
  const RunState from = run_;
  const RunStep step = coordinator_run_next(from, e, radio_trust());
  if (step.refusal != Status::ok) return RequestResult::refused(step.refusal, kNoDetail, step.reason);
  if (e == RunEvent::distribute && step.next == RunState::distributing) {
    const RequestResult ok = distribute();
    if (!ok.ok()) return ok;
  }
  if (e == RunEvent::distribute) start_mode_ = proto::NetMode::distributed;
  if (e == RunEvent::centralize) start_mode_ = proto::NetMode::centralized;
  run_ = step.next;
  gateway_after_event(from, e);
  // A start in distributed mode goes on into it (when there is a table to push).
  if (e == RunEvent::start && from != run_ && start_mode_ == proto::NetMode::distributed &&
      distribute().ok()) {
    const RunState started = run_;
    run_ = coordinator_run_next(started, RunEvent::distribute, radio_trust()).next;
    gateway_after_event(started, RunEvent::distribute);
  }
  // Actions that belong to the event, not to the state: every estop request
  // stops again (a host repeating estop must never be ignored), every arm
  // is broadcast (modules stopped or in fail-safe need it to move again).
  // An estop also withdraws any arm the host gave earlier; an arm is owed to
  // every module until it reports armed (coordinator_sends_arm).
  if (e == RunEvent::estop) {
    for (ModuleTrack& t : track_) t.host_arm_pending = false;
    enter_estop();
  }
  if (e == RunEvent::arm) {
    if (from == RunState::estopped) (void)save_u32(store_, StoreKey::estop, 0);
    for (ModuleTrack& t : track_) t.host_arm_pending = true;
    start_burst(proto::RadioOp::arm, kBroadcastId, 0, 0);
  }
  return RequestResult::done();
}

void Coordinator::enter_estop() {
  const uint64_t now = clock_.now_us();
  for (size_t i = 0; i < kMaxNodes; ++i) nodes_.cmp[i] = 0;
  (void)save_u32(store_, StoreKey::estop, 1);  // the RAM latch holds even if the store fails
  start_burst(proto::RadioOp::estop, kBroadcastId, 0, 0);
  run_bursts(now);  // the first frame goes out now, not at the next poll
}

void Coordinator::tick() {
  const uint64_t now = clock_.now_us();
  if (now >= ticks_.next_us + ticks_.period_us) stats_.count(proto::Stat::tick_overruns);
  // In distributed mode a committed table is pushed to the modules and
  // swapped in at the switch instant (gateway_tick), not here.
  const bool gateway = coordinator_run_outputs(run_).gateway;
  if (run_ != RunState::distributed && tables_.apply_pending(&table_, &ticks_.period_us, stats_)) {
    law_.prepare(table_, learner_);
  }
  if (gateway) gateway_tick(now);
  const RunOutputs out = coordinator_run_outputs(run_);

  track_modules();
  if (run_ == RunState::distributed) {
    relay_phases(now);
  } else {
    LawInputs in{nodes_.angle, nodes_.known, extra_, 0, nodes_.hold_base, nodes_.in_order, out.law};
    if (out.law) in.extra_count = learner_.extra_edges(extra_, sizeof extra_ / sizeof extra_[0]);
    law_.tick(table_, in, nodes_.cmp, &order_);
  }

  send_commands();
  if (cfg_.telemetry) send_telemetry();

  if (out.learner && learner_.running()) {
    proto::LearnerEvent ev[Learner::kMaxEventsPerStep];
    const float err = phase_error_rad(order_, learner_.config().target_rad);
    const size_t n = learner_.step(ticks_.index, ticks_.period_us, err, ev, Learner::kMaxEventsPerStep);
    for (size_t k = 0; k < n; ++k) send_learner_event(ev[k]);
  }

  stats_.count(proto::Stat::ticks);
  ++ticks_.index;
  ticks_.next_us += ticks_.period_us;
  if (ticks_.next_us <= now) ticks_.next_us = now + ticks_.period_us;  // skip missed ticks, do not burst
}

void Coordinator::track_modules() {
  const size_t modules = table_.modules();
  const uint32_t late = cfg_.missing_ticks;
  const uint64_t now_us = clock_.now_us();
  const RunOutputs out = coordinator_run_outputs(run_);
  for (size_t m = 0; m < modules; ++m) {
    ModuleTrack& t = track_[m];
    const uint32_t now_tick = ticks_.index;
    if (t.fresh) t.last_report_tick = now_tick;
    const bool missing = !t.heard || now_tick - t.last_report_tick > late;
    uint8_t flags = 0;
    if (!t.deactivated) flags |= proto::NodeFlag::active;
    if (!t.fresh) flags |= proto::NodeFlag::stale;
    if (missing) flags |= proto::NodeFlag::missing;
    if (t.status & proto::ModuleStatusFlag::failsafe) flags |= proto::NodeFlag::failsafe;
    // The fail-safe's age as the coordinator sees it: from the last report
    // before the module went silent or reported fail-safe (it may have
    // stopped right after it; longer is the safe side) until it reports
    // without the fail-safe again. A module whose first report since our boot
    // shows the fail-safe has an unknown past: its age starts there.
    const bool in_failsafe = (t.status & proto::ModuleStatusFlag::failsafe) != 0;
    if (t.fresh && !in_failsafe) {
      t.halted = false;
      if (t.status & proto::ModuleStatusFlag::armed) t.host_arm_pending = false;
    } else if (t.heard && (missing || in_failsafe) && !t.halted) {
      t.halted = true;
      t.halted_since_us = t.last_report_us != 0 ? t.last_report_us : now_us;
    }
    if (t.fresh) t.last_report_us = now_us;
    for (size_t side = 0; side < 2; ++side) {
      nodes_.flags[2 * m + side] = flags;
      nodes_.hold_base[2 * m + side] = (t.deactivated || missing) ? 1 : 0;
      nodes_.in_order[2 * m + side] = (t.heard && !t.deactivated && !missing) ? 1 : 0;
      // A deactivated module's last angles keep driving the others (the
      // paper's unit deactivation). A missing one's do not: its legs have
      // stopped (fail-safe) or it is gone, and a frozen phase pulling every
      // neighbour towards it would break the synchrony of the rest. A node
      // never reported pulls on nobody either.
      nodes_.known[2 * m + side] = (t.heard && (t.deactivated || !missing)) ? 1 : 0;
    }
    if (t.fresh) {
      // A module that reports but does not echo our recent ticks cannot hear
      // us: most likely it rebooted and now wants a newer coordinator epoch
      // than the one we use. Bump once per module boot (bounded store writes).
      const bool hearing = t.last_heard_tick <= now_tick && now_tick - t.last_heard_tick <= late + 1;
      t.deaf_ticks = hearing ? 0 : t.deaf_ticks + 1;
      if (t.deaf_ticks > late && t.bumped_for_epoch != t.epoch_seen) {
        t.bumped_for_epoch = t.epoch_seen;
        t.deaf_ticks = 0;
        bump_epoch();
      }
      if (t.deactivated) {
        // It still talks, so it missed the deactivate frames: say it again.
        send_control(proto::RadioOp::deactivate, static_cast<uint8_t>(m), table_.base(2 * m), table_.base(2 * m + 1));
      } else {
        const ArmFacts facts{t.status, t.host_arm_pending, t.halted ? now_us - t.halted_since_us : 0};
        if (coordinator_sends_arm(out, facts, rearm_max_failsafe_ms_)) {
          send_control(proto::RadioOp::arm, static_cast<uint8_t>(m), 0, 0);
        }
      }
      t.reactivating = false;
    } else if (t.reactivating) {
      send_control(proto::RadioOp::reactivate, static_cast<uint8_t>(m), 0, 0);
    }
    t.fresh = false;
  }
  for (size_t i = 2 * modules; i < kMaxNodes; ++i) {
    nodes_.flags[i] = 0;
    nodes_.hold_base[i] = 1;
    nodes_.known[i] = 0;
    nodes_.in_order[i] = 0;
  }
}

}  // namespace sg
