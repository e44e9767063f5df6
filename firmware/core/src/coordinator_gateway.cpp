// The coordinator as a gateway in distributed mode (protocol SPEC 3.3):
// pushing every module its rows, one scheduled switch for all (or an abort
// everywhere), relaying telemetry from the phase reports it hears, telling
// the host which modules run another table. Not in the control loop.
#include "sg/coordinator.hpp"
#include "sg/fast_math.hpp"
#include "sg/module.hpp"

namespace sg {
namespace {

// "<prefix> 3 5 12" into out: the host is told which modules, not only that.
void module_list(const char* prefix, uint64_t mask, char* out, size_t cap) {
  size_t n = 0;
  for (const char* c = prefix; *c != '\0' && n + 1 < cap; ++c) out[n++] = *c;
  for (size_t m = 0; m < 64; ++m) {
    if (((mask >> m) & 1u) == 0 || n + 4 >= cap) continue;
    out[n++] = ' ';
    if (m >= 10) out[n++] = static_cast<char>('0' + m / 10);
    out[n++] = static_cast<char>('0' + m % 10);
  }
  out[n] = '\0';
}

}  // namespace

uint32_t Coordinator::stale_us() const {
  // The modules' own stale time: their fail-safe hold with the firmware's defaults.
  const ModuleConfig m{};
  const uint64_t hold = static_cast<uint64_t>(ticks_.period_us) * m.hold_ticks_x2 / 2;
  return static_cast<uint32_t>(hold > m.failsafe_max_us ? m.failsafe_max_us : hold);
}

RequestResult Coordinator::distribute() {
  // A table committed but not yet swapped in is pushed instead (gateway_tick).
  if (table_.modules() == 0 && !tables_.pending()) {
    return RequestResult::refused(Status::bad_state, kNoDetail, "no graph table: push one first");
  }
  if (!session_.sending()) return RequestResult::refused(Status::not_provisioned, kNoDetail, "radio off: provision first");
  return RequestResult::done();
}

void Coordinator::gateway_after_event(RunState from, RunEvent e) {
  const bool was = coordinator_run_outputs(from).gateway;
  const bool is = coordinator_run_outputs(run_).gateway;
  if (!was && is) return;  // gateway_tick starts the push
  if (was && !is) {
    switch_.used = false;  // a switch not yet at its instant is called off
    if (push_.hash != 0) start_switch(proto::SwitchOp::abort, proto::NetMode::centralized, push_.hash, 0, false);
    push_ = Push{};
    // An estop reaches the modules as an estop; every other way out returns
    // them to centralized mode now, where the coordinator drives them again.
    if (e != RunEvent::estop) {
      start_switch(proto::SwitchOp::commit, proto::NetMode::centralized, table_.hash(), clock_.now_us(), false);
    }
  }
}

void Coordinator::start_push(const TableBlob& blob, bool of_pending) {
  push_.hash = blob.info.hash;
  push_.of_pending = of_pending;
  push_.deadline_tick = ticks_.index + cfg_.push_timeout_ticks;
  push_.cursor = 0;
  for (ModuleTrack& t : track_) t.staged_hash = 0;  // only reports from now on count
}

void Coordinator::send_rows_round() {
  const TableBlob* blob = push_.of_pending ? tables_.pending_blob() : tables_.active();
  if (blob == nullptr || blob->info.hash != push_.hash) return;
  const size_t modules = blob->info.modules;
  const uint32_t period = blob->info.tick_period_us != 0 ? blob->info.tick_period_us : ticks_.period_us;
  size_t frames = 0;
  for (size_t k = 0; k < modules && frames < cfg_.rows_frames_per_tick; ++k) {
    const size_t m = (push_.cursor + k) % modules;
    const ModuleTrack& t = track_[m];
    // A module in distributed mode on these rows already has them.
    if (t.staged_hash == push_.hash || t.running_hash == push_.hash) continue;
    rows_of(*blob, m, period, &rows_scratch_);
    const size_t parts = rows_parts(rows_scratch_);
    for (size_t part = 0; part < parts; ++part) {
      proto::RadioRows r;
      rows_part(rows_scratch_, part, &r);
      (void)send_radio(r);  // a lost part is sent again next round
      ++frames;
    }
    push_.cursor = static_cast<uint16_t>((m + 1) % modules);
  }
}

void Coordinator::start_switch(proto::SwitchOp op, proto::NetMode mode, uint32_t hash, uint64_t at_us,
                               bool apply_pending) {
  switch_.used = true;
  switch_.op = op;
  switch_.mode = mode;
  switch_.hash = hash;
  switch_.at_us = at_us;
  switch_.apply_pending = apply_pending;
  switch_.fired = op == proto::SwitchOp::abort;  // an abort has no instant
  switch_.remaining = cfg_.switch_copies == 0 ? 1 : cfg_.switch_copies;
  switch_.next_us = clock_.now_us();
  run_switch(switch_.next_us);
}

void Coordinator::run_switch(uint64_t now_us) {
  if (!switch_.used) return;
  if (switch_.remaining > 0 && now_us >= switch_.next_us) {
    proto::RadioTableSwitch f;
    f.op = switch_.op;
    f.table_hash = switch_.hash;
    f.mode = switch_.mode;
    // Every copy names the same instant: the delay left until it.
    f.delay_us = switch_.at_us > now_us ? static_cast<uint32_t>(switch_.at_us - now_us) : 0;
    (void)send_radio(f);
    --switch_.remaining;
    switch_.next_us = now_us + cfg_.repeat_interval_us;
  }
  if (!switch_.fired && now_us >= switch_.at_us) {
    // Our side of the instant: our copy of the table, and (from distributing)
    // the commands stop here, not before: until the instant the modules are
    // still driven centrally.
    switch_.fired = true;
    if (switch_.apply_pending && tables_.apply_pending(&table_, &ticks_.period_us, stats_)) law_.prepare(table_, learner_);
    switch_.apply_pending = false;
    if (switch_.mode == proto::NetMode::distributed) {
      run_ = coordinator_run_next(run_, RunEvent::rows_staged, radio_trust()).next;
    }
  }
  if (switch_.remaining == 0 && switch_.fired) switch_.used = false;
}

void Coordinator::gateway_tick(uint64_t now_us) {
  // Distributing (still centralized): the table in use is pushed. In
  // distributed mode a table the host commits is pushed, not swapped in at
  // the tick boundary, and swapped in at the switch instant.
  if (run_ == RunState::distributing) {
    const TableBlob* act = tables_.active();
    if (act != nullptr && push_.hash != act->info.hash && !switch_.used) start_push(*act, false);
  } else {
    const TableBlob* pend = tables_.pending_blob();
    if (pend != nullptr && push_.hash != pend->info.hash && !switch_.used) start_push(*pend, true);
    // A module heard outside distributed mode that did not stop for a
    // reason (it rebooted: disarmed) rejoins: armed, sent its rows, switched.
    // One in fail-safe or estop waits for the host, as in centralized mode.
    const TableBlob* act = tables_.active();
    if (push_.hash == 0 && !switch_.used && act != nullptr) {
      bool rejoin = false;
      for (size_t m = 0; m < table_.modules(); ++m) {
        const ModuleTrack& t = track_[m];
        const uint8_t stop = proto::ModuleStatusFlag::failsafe | proto::ModuleStatusFlag::estop;
        rejoin = rejoin || (t.fresh && (t.status & (proto::ModuleStatusFlag::distributed | stop)) == 0);
      }
      if (rejoin) start_push(*act, false);
    }
  }
  if (run_ == RunState::distributed && push_.hash != 0) {
    for (size_t m = 0; m < table_.modules(); ++m) {
      const ModuleTrack& t = track_[m];
      if (t.fresh && t.status == 0) send_control(proto::RadioOp::arm, static_cast<uint8_t>(m), 0, 0);  // booted
    }
  }
  if (push_.hash == 0) return;
  const TableBlob* blob = push_.of_pending ? tables_.pending_blob() : tables_.active();
  if (blob == nullptr || blob->info.hash != push_.hash) {
    push_ = Push{};  // the table went away (replaced or dropped): nothing to switch to
    return;
  }
  uint64_t missing = 0;
  for (size_t m = 0; m < blob->info.modules; ++m) {
    // Staged, and armed (a module that is not would ignore the switch and stay stopped).
    const ModuleTrack& t = track_[m];
    const uint8_t st = t.status;
    const bool armed = (st & proto::ModuleStatusFlag::armed) != 0 &&
                       (st & (proto::ModuleStatusFlag::failsafe | proto::ModuleStatusFlag::estop)) == 0;
    if (!armed || (t.staged_hash != push_.hash && t.running_hash != push_.hash)) missing |= uint64_t{1} << m;
  }
  const bool all = missing == 0;
  if (all) {
    const uint64_t at = now_us + static_cast<uint64_t>(cfg_.switch_lead_ticks) * ticks_.period_us;
    start_switch(proto::SwitchOp::commit, proto::NetMode::distributed, push_.hash, at, push_.of_pending);
    push_ = Push{};  // distributing until the instant (run_switch)
    return;
  }
  if (ticks_.index >= push_.deadline_tick) {
    start_switch(proto::SwitchOp::abort, proto::NetMode::centralized, push_.hash, 0, false);
    char text[96];
    module_list("table push aborted, rows not staged by modules", missing, text, sizeof text);
    send_log(proto::LogLevel::warning, text);
    const bool of_pending = push_.of_pending;
    push_ = Push{};
    if (of_pending) tables_.drop_pending();
    const RunState from = run_;
    run_ = coordinator_run_next(from, RunEvent::rows_timeout, radio_trust()).next;
    return;
  }
  send_rows_round();
}

void Coordinator::on_phase(const proto::RadioHeader& h, const proto::RadioPhase& p) {
  ModuleTrack& t = track_[h.sender];
  // A module that hears nobody since its boot refuses our epoch: a new one,
  // once per its epoch (its phase reports echo no tick of ours).
  if ((p.status & proto::ModuleStatusFlag::unheard) != 0 && t.bumped_for_epoch != h.epoch) {
    bump_epoch();
    t.bumped_for_epoch = h.epoch;
  }
  t.epoch_seen = h.epoch;
  t.heard = true;
  t.fresh = true;
  t.status = p.status;
  t.last_heard_tick = ticks_.index;  // its liveness is not ours to judge by tick echoes
  t.staged_hash = p.staged_hash;
  t.running_hash = p.table_hash;
  peers_.note(h.sender, p, clock_.now_us());
  nodes_.angle[2u * h.sender] = p.angle_left;
  nodes_.angle[2u * h.sender + 1] = p.angle_right;
}

void Coordinator::relay_phases(uint64_t now_us) {
  // Telemetry from what the modules report: angles extrapolated to this
  // instant like a module does, the comparators they applied, and the order
  // parameters of those angles (the law itself is not run here).
  const size_t modules = table_.modules();
  const uint32_t stale = stale_us();
  uint64_t ood = 0;
  for (size_t m = 0; m < modules; ++m) {
    const bool fresh = peers_.fresh(m, now_us, stale);
    const proto::RadioPhase& p = peers_.last(m);
    const bool on_phase = fresh && (track_[m].status & proto::ModuleStatusFlag::distributed) != 0;
    if (on_phase && track_[m].running_hash != table_.hash()) ood |= uint64_t{1} << m;
    for (size_t side = 0; side < 2; ++side) {
      const size_t node = 2 * m + side;
      if (on_phase) {
        nodes_.angle[node] = peers_.angle_at(m, side, now_us, stale);
        nodes_.cmp[node] = side == 0 ? p.cmp_left : p.cmp_right;
      } else {
        nodes_.cmp[node] = 0;
      }
      if ((ood >> m) & 1u) nodes_.flags[node] |= proto::NodeFlag::out_of_date;
    }
  }
  if (ood != out_of_date_ && ood != 0) {
    char text[96];
    module_list("modules out of date (another table):", ood, text, sizeof text);
    send_log(proto::LogLevel::warning, text);
  }
  out_of_date_ = ood;
  LawInputs in{nodes_.angle, nodes_.known, extra_, 0, nodes_.hold_base, nodes_.in_order, false};
  uint16_t unused[kMaxNodes];
  law_.tick(table_, in, unused, &order_);
}

}  // namespace sg
