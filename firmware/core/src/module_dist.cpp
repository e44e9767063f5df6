// A module in distributed mode (protocol SPEC 3.3): staging its rows,
// the scheduled switch, its own tick of the law from its in-neighbours'
// extrapolated phases, the phase report, the neighbour fail-safe and the
// estop re-broadcast. See module.hpp for the safety rules.
#include "sg/fast_math.hpp"
#include "sg/module.hpp"

namespace sg {

uint32_t Module::hold_us() const {
  uint64_t hold = static_cast<uint64_t>(period_us_) * cfg_.hold_ticks_x2 / 2;
  if (hold > cfg_.failsafe_max_us) hold = cfg_.failsafe_max_us;
  return static_cast<uint32_t>(hold);
}

void Module::on_peer_frame(const proto::RadioHeader& h, const uint8_t* body, size_t body_len) {
  const size_t peer = 1u + h.sender;
  if (session_.check(peer, h) != Status::ok) return;
  // Decode and check completely before accepting: a refused frame changes nothing.
  proto::RadioPhase ph;
  proto::RadioControl ctl;
  bool ok = false;
  switch (h.kind) {
    case proto::RadioKind::phase:
      ok = proto::decode(body, body_len, &ph) == Status::ok &&
           ph.omega_left <= static_cast<int32_t>(proto::kMaxOmegaCps) &&
           ph.omega_left >= -static_cast<int32_t>(proto::kMaxOmegaCps) &&
           ph.omega_right <= static_cast<int32_t>(proto::kMaxOmegaCps) &&
           ph.omega_right >= -static_cast<int32_t>(proto::kMaxOmegaCps);
      break;
    case proto::RadioKind::control:
      // From a module only the estop re-broadcast means anything.
      ok = proto::decode(body, body_len, &ctl) == Status::ok && ctl.op == proto::RadioOp::estop &&
           ctl.target == kBroadcastId;
      break;
    case proto::RadioKind::report: return;  // centralized traffic, meant for the coordinator
    default: break;
  }
  if (!ok) {
    stats_.count(proto::Stat::radio_malformed);
    return;
  }
  if (session_.accept(peer, h, nullptr) != Status::ok) return;
  heard_peer_ = true;
  const uint64_t now = clock_.now_us();
  if (h.kind == proto::RadioKind::control) {
    handle(ModuleEvent::estop);
    return;
  }
  peers_.note(h.sender, ph, now);
  // A peer that hears nobody since its boot refuses our current epoch (its
  // floor for us is at or above it): a new epoch of ours, once per its epoch.
  if ((ph.status & proto::ModuleStatusFlag::unheard) != 0 && bumped_for_[h.sender] != h.epoch) {
    bumped_for_[h.sender] = h.epoch;
    (void)session_.new_epoch();
  }
  // Liveness in distributed mode: an in-neighbour's report (any module's,
  // for rows with no in-neighbour).
  bool any_in = false;
  for (size_t m = 0; m < rows_.modules && !any_in; ++m) any_in = rows_.has_in_neighbour(m);
  if (!any_in || rows_.has_in_neighbour(h.sender)) last_peer_us_ = now;
}

void Module::on_rows(const proto::RadioRows& r) {
  if (r.target != session_.device_id()) return;
  const Status s = stage_.take(r, session_.device_id());
  // A part out of order only waits for the next round; a part that breaks
  // a rule is counted (the staging was dropped, the active rows untouched).
  if (s != Status::ok && s != Status::table_bad_offset) stats_.count(proto::Stat::radio_malformed);
  // The gateway's sign to schedule the switch: one phase report saying what
  // is staged, each time a round of parts completes it (a lost one is
  // answered again after the gateway's next round).
  if (s == Status::ok && stage_.complete() && r.part + 1 == r.parts && session_.sending()) {
    read_angles();
    send_phase(clock_.now_us(), rad_to_counts(angle_rad_[0]), rad_to_counts(angle_rad_[1]), 0, 0);
  }
}

void Module::on_switch(const proto::RadioTableSwitch& s) {
  if (s.op == proto::SwitchOp::abort) {
    if (stage_.table_hash() == s.table_hash) stage_.drop();
    if (switch_.set && switch_.table_hash == s.table_hash) switch_.set = false;
    return;
  }
  // Every copy names the same instant; the first one heard sets it.
  if (switch_.set && switch_.table_hash == s.table_hash && switch_.mode == s.mode) return;
  switch_.set = true;
  switch_.table_hash = s.table_hash;
  switch_.mode = s.mode;
  switch_.at_us = clock_.now_us() + s.delay_us;
}

void Module::run_switch(uint64_t now) {
  if (!switch_.set || now < switch_.at_us) return;
  switch_.set = false;
  if (switch_.mode == proto::NetMode::centralized) {
    handle(ModuleEvent::go_centralized);
    return;
  }
  const bool staged = stage_.complete() && stage_.table_hash() == switch_.table_hash;
  if (!staged) {
    // Missed the rows: the old rows stay, and our reports say which.
    if (rows_.table_hash != switch_.table_hash) stats_.count(proto::Stat::tables_rejected);
    return;
  }
  rows_ = stage_.rows();
  stage_.drop();
  if (rows_.tick_period_us != 0) period_us_ = rows_.tick_period_us;
  stats_.count(proto::Stat::tables_applied);
  if (module_outputs(state_).phase_reports) return;  // already distributed: the new rows from the next tick
  handle(ModuleEvent::go_distributed);
}

void Module::enter_distributed(uint64_t now) {
  peers_.clear();
  last_peer_us_ = now;  // the neighbours get one hold time to be heard
  next_own_tick_us_ = now;
  tick_sampled_ = false;
  own_cmp_[0] = rows_.base[0];
  own_cmp_[1] = rows_.base[1];
}

void Module::read_angles() {
  bool fault = false;
  for (size_t side = 0; side < 2; ++side) {
    float a = 0.0f;
    if (encoder_.read_angle(static_cast<Side>(side), &a) == Status::ok && is_finite(a)) {
      angle_rad_[side] = a;
    } else {
      fault = true;  // the last good angle, and the report says so
    }
  }
  encoder_fault_ = fault;
}

void Module::distributed_tick(uint64_t now) {
  read_angles();
  uint16_t a[2] = {rad_to_counts(angle_rad_[0]), rad_to_counts(angle_rad_[1])};
  for (size_t side = 0; side < 2; ++side) {
    omega_[side] = tick_sampled_ ? omega_cps(tick_angle_[side], a[side], now - tick_sample_us_) : 0;
    tick_angle_[side] = a[side];
  }
  tick_sampled_ = true;
  tick_sample_us_ = now;

  // The law's inputs, gathered: our own legs as measured, every other source
  // from its latest report extrapolated to now, or nothing once stale.
  const uint8_t self = session_.device_id();
  const uint32_t stale = hold_us();
  for (size_t side = 0; side < 2; ++side) {
    const SinCos sc = sincos_counts(a[side]);
    phase_.sin_v[2u * self + side] = sc.s;
    phase_.cos_v[2u * self + side] = sc.c;
  }
  for (size_t e = 0; e < rows_.edges(); ++e) {
    const uint8_t j = rows_.src[e];
    const size_t m = j / 2u;
    if (m == self) continue;
    if (peers_.fresh(m, now, stale)) {
      const SinCos sc = sincos_counts(peers_.angle_at(m, j & 1u, now, stale));
      phase_.sin_v[j] = sc.s;
      phase_.cos_v[j] = sc.c;
    } else {
      phase_.sin_v[j] = 0.0f;  // pulls on nobody, as a missing module does centrally
      phase_.cos_v[j] = 0.0f;
    }
  }
  compute_rows(rows_, phase_, own_cmp_);
  drive_outputs();
  send_phase(now, a[0], a[1], omega_[0], omega_[1]);

  next_own_tick_us_ += period_us_;
  if (next_own_tick_us_ <= now) next_own_tick_us_ = now + period_us_;  // fell behind: do not burst
}

void Module::send_phase(uint64_t sample_us, uint16_t left, uint16_t right, int32_t omega_left,
                        int32_t omega_right) {
  proto::RadioPhase p;
  p.local_us = static_cast<uint32_t>(sample_us);
  p.angle_left = left;
  p.angle_right = right;
  p.omega_left = omega_left;
  p.omega_right = omega_right;
  p.cmp_left = applied_[0];
  p.cmp_right = applied_[1];
  p.table_hash = rows_.table_hash;
  p.staged_hash = stage_.staged_hash();
  p.status = status_flags();
  if (!heard_peer_) p.status |= proto::ModuleStatusFlag::unheard;
  size_t len = 0;
  if (session_.seal(p, radio_buf_, sizeof radio_buf_, &len) != Status::ok) return;
  if (radio_.send(radio_buf_, len) == Status::ok) stats_.count(proto::Stat::radio_tx);
}

void Module::rebroadcast_estop(uint64_t now) {
  if (now >= estop_until_us_ || now < estop_next_us_ || !session_.sending()) return;
  estop_next_us_ = now + cfg_.estop_repeat_us;
  proto::RadioControl c;
  c.op = proto::RadioOp::estop;
  c.target = kBroadcastId;
  size_t len = 0;
  if (session_.seal(c, radio_buf_, sizeof radio_buf_, &len) != Status::ok) return;
  if (radio_.send(radio_buf_, len) == Status::ok) stats_.count(proto::Stat::radio_tx);
}

}  // namespace sg
