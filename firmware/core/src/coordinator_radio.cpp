// Coordinator radio traffic: sealing with (epoch, counter), commands per
// tick, repeated control frames, and checking every module report.
#include "sg/bytes.hpp"
#include "sg/coordinator.hpp"

namespace sg {
namespace {
constexpr size_t kMaxFramesPerPoll = 4 * kMaxModules;  // bounds one poll()
}

void Coordinator::bump_epoch() {
  // An epoch that is not persisted could be used again after a reboot, which
  // would let recordings of it be replayed: the session goes silent instead
  // (modules go to their fail-safe) until the next begin().
  if (session_.new_epoch() != Status::ok) send_log(proto::LogLevel::error, "epoch not saved: radio off until reboot");
}

template <class M>
Status Coordinator::send_radio(const M& m) {
  size_t len = 0;
  const bool was_persisted = session_.epoch_persisted();
  const Status s = session_.seal(m, radio_buf_, sizeof radio_buf_, &len);
  if (s != Status::ok) return s;
  // The counter wrapped and the new epoch could not be stored: this frame,
  // sealed with the old epoch, is still the last one to go out.
  if (was_persisted && !session_.epoch_persisted()) send_log(proto::LogLevel::error, "epoch not saved: radio off until reboot");
  const Status w = radio_.send(radio_buf_, len);
  if (w == Status::ok) stats_.count(proto::Stat::radio_tx);
  return w;
}

void Coordinator::send_control(proto::RadioOp op, uint8_t target, uint16_t base_left, uint16_t base_right) {
  proto::RadioControl c;
  c.op = op;
  c.target = target;
  c.base_left = base_left;
  c.base_right = base_right;
  (void)send_radio(c);  // a lost frame is repeated by the burst or the next tick
}

void Coordinator::start_burst(proto::RadioOp op, uint8_t target, uint16_t base_left, uint16_t base_right) {
  const uint64_t now = clock_.now_us();
  // One burst per (op target): a newer request replaces an older one. A
  // broadcast arm or estop makes every other pending burst obsolete.
  const bool global = target == kBroadcastId && (op == proto::RadioOp::arm || op == proto::RadioOp::estop);
  Burst* slot = nullptr;
  for (Burst& b : burst_) {
    if (!b.used) continue;
    if (global || b.target == target) b.used = false;
  }
  for (Burst& b : burst_) {
    if (!b.used) {
      slot = &b;
      break;
    }
  }
  if (slot == nullptr) slot = &burst_[0];  // full: the oldest slot yields
  slot->used = true;
  slot->op = op;
  slot->target = target;
  slot->base_left = base_left;
  slot->base_right = base_right;
  slot->remaining = cfg_.control_repeats;
  slot->next_us = now;
  slot->until_us = now + cfg_.estop_burst_us;
}

void Coordinator::run_bursts(uint64_t now_us) {
  for (Burst& b : burst_) {
    if (!b.used || now_us < b.next_us) continue;
    send_control(b.op, b.target, b.base_left, b.base_right);
    b.next_us = now_us + cfg_.repeat_interval_us;
    if (b.op == proto::RadioOp::estop) {
      if (now_us >= b.until_us) b.used = false;  // afterwards every tick repeats it
    } else if (b.remaining <= 1) {
      b.used = false;
    } else {
      --b.remaining;
    }
  }
}

void Coordinator::send_commands() {
  if (!session_.sending()) return;
  const size_t nodes = table_.nodes();
  const uint8_t state = state_flags();
  if (coordinator_run_outputs(run_).estop_frames) send_control(proto::RadioOp::estop, kBroadcastId, 0, 0);
  if (nodes == 0 || !coordinator_run_outputs(run_).commands) {
    // Distributed mode: no commands, but the modules still learn our epoch.
    proto::RadioHeartbeat hb;
    hb.tick = ticks_.index;
    hb.state = state;
    (void)send_radio(hb);
    return;
  }
  // Each copy is the same command with its own counter, sent back to back:
  // a module that got one applies the same values again, and every copy
  // lands at the tick instant (no effect on the timing of the law).
  const uint8_t copies = cfg_.command_copies == 0 ? 1 : cfg_.command_copies;
  for (uint8_t copy = 0; copy < copies; ++copy) {
    for (size_t first = 0; first < nodes; first += proto::kRadioCmpPerFrame) {
      proto::RadioCommand c;
      c.tick = ticks_.index;
      c.period_us = ticks_.period_us;
      c.state = state;
      c.first = static_cast<uint8_t>(first);
      size_t n = nodes - first;
      if (n > proto::kRadioCmpPerFrame) n = proto::kRadioCmpPerFrame;
      c.cmp.size = static_cast<uint16_t>(n);
      for (size_t k = 0; k < n; ++k) c.cmp.data[k] = nodes_.cmp[first + k];
      (void)send_radio(c);
    }
  }
}

void Coordinator::drain_radio() {
  session_.receive_each(radio_, radio_buf_, sizeof radio_buf_, kMaxFramesPerPoll,
                        [this](size_t len) { on_radio_frame(len); });
}

void Coordinator::on_radio_frame(size_t len) {
  if (!session_.listening()) return;  // no floors: every report could be a recording
  proto::RadioHeader h{};
  const uint8_t* body = nullptr;
  size_t body_len = 0;
  if (session_.open(radio_buf_, len, &h, &body, &body_len) != Status::ok) return;
  if (h.sender == kCoordinatorId) return;  // our own broadcast echoed back
  // A module's estop re-broadcast is for its peers: the stop came from us.
  if (h.kind == proto::RadioKind::control && h.sender < table_.modules()) return;
  proto::RadioReport r;
  proto::RadioPhase p;
  bool ok = h.sender < table_.modules();
  if (ok && h.kind == proto::RadioKind::report) {
    ok = proto::decode(body, body_len, &r) == Status::ok;
  } else if (ok && h.kind == proto::RadioKind::phase) {
    ok = proto::decode(body, body_len, &p) == Status::ok;
  } else {
    ok = false;
  }
  if (!ok) {
    stats_.count(proto::Stat::radio_malformed);
    return;
  }
  if (session_.accept(h.sender, h, nullptr) != Status::ok) return;
  if (h.kind == proto::RadioKind::phase) {
    on_phase(h, p);
  } else {
    on_report(h, r);
  }
}

void Coordinator::on_report(const proto::RadioHeader& h, const proto::RadioReport& r) {
  ModuleTrack& t = track_[h.sender];
  const uint32_t late = cfg_.missing_ticks;
  const bool hearing = r.tick <= ticks_.index && ticks_.index - r.tick <= late + 1u;
  if (t.heard && h.epoch > t.epoch_seen && !hearing && t.bumped_for_epoch != h.epoch) {
    // The module rebooted: it now trusts only coordinator epochs above the
    // one it persisted, i.e. above ours. Start a new session for it. A module
    // that moved to a new epoch because it saw our new epoch still echoes our
    // recent ticks: no bump then, or the two would bump each other forever.
    bump_epoch();
    t.bumped_for_epoch = h.epoch;
  }
  t.epoch_seen = h.epoch;
  t.heard = true;
  t.fresh = true;
  t.status = r.status;
  t.last_heard_tick = r.tick;
  t.running_hash = 0;  // a plain report: centralized
  nodes_.angle[2u * h.sender] = r.angle_left;
  nodes_.angle[2u * h.sender + 1] = r.angle_right;
}

}  // namespace sg

namespace sg {
// The gateway's frames (coordinator_gateway.cpp) are sealed here too.
template Status Coordinator::send_radio<proto::RadioRows>(const proto::RadioRows&);
template Status Coordinator::send_radio<proto::RadioTableSwitch>(const proto::RadioTableSwitch&);
}  // namespace sg
