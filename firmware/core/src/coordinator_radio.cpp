// Coordinator radio traffic: sealing with (epoch, counter), commands per
// tick, repeated control frames, and checking every module report.
#include "sg/bytes.hpp"
#include "sg/coordinator.hpp"

namespace sg {
namespace {
constexpr size_t kMaxFramesPerPoll = 4 * kMaxModules;  // bounds one poll()
}

void Coordinator::bump_epoch() {
  ++epoch_;
  counter_ = 0;
  // An epoch that is not persisted could be used again after a reboot, which
  // would let recordings of it be replayed: stay silent instead (modules go
  // to their fail-safe) until the next begin().
  if (save_u32(store_, StoreKey::boot_epoch, epoch_) != Status::ok) {
    epoch_ok_ = false;
    send_log(proto::LogLevel::error, "epoch not saved: radio off until reboot");
  }
}

// Record: version u8 (1), then u32 per module slot (kMaxModules). A module
// never heard has 0; after a reboot its floor is the stored epoch + 1, so
// every report recorded before the reboot is refused (the module moves to a
// new epoch when it sees our new one, see Module::on_frame).
namespace {
constexpr uint8_t kModuleEpochsVersion = 1;
constexpr size_t kModuleEpochsBytes = 1 + 4 * kMaxModules;
}  // namespace

Status Coordinator::load_module_epochs() {
  uint8_t rec[kModuleEpochsBytes + 1];
  size_t len = 0;
  const Status s = store_.load(StoreKey::module_epochs, rec, sizeof rec, &len);
  for (size_t m = 0; m < kMaxModules; ++m) {
    module_epoch_[m] = 0;
    guard_[m] = ReplayGuard{};
  }
  if (s == Status::not_found) return Status::ok;
  if (s != Status::ok || len != kModuleEpochsBytes || rec[0] != kModuleEpochsVersion) return Status::store_error;
  for (size_t m = 0; m < kMaxModules; ++m) {
    module_epoch_[m] = load_u32(rec + 1 + 4 * m);
    if (module_epoch_[m] != 0) guard_[m].reset_floor(module_epoch_[m] + 1);
  }
  return Status::ok;
}

Status Coordinator::clear_module_epochs() {
  uint8_t rec[kModuleEpochsBytes] = {};
  rec[0] = kModuleEpochsVersion;
  if (store_.save(StoreKey::module_epochs, rec, sizeof rec) != Status::ok) return Status::store_error;
  for (size_t m = 0; m < kMaxModules; ++m) {
    module_epoch_[m] = 0;
    guard_[m] = ReplayGuard{};
    track_[m] = ModuleTrack{};
  }
  floors_ok_ = true;
  return Status::ok;
}

Status Coordinator::raise_module_epoch(uint8_t module, uint32_t epoch) {
  if (epoch <= module_epoch_[module]) return Status::ok;
  uint8_t rec[kModuleEpochsBytes];
  rec[0] = kModuleEpochsVersion;
  for (size_t m = 0; m < kMaxModules; ++m) store_u32(rec + 1 + 4 * m, m == module ? epoch : module_epoch_[m]);
  if (store_.save(StoreKey::module_epochs, rec, sizeof rec) != Status::ok) return Status::store_error;
  module_epoch_[module] = epoch;
  return Status::ok;
}

void Coordinator::next_counter() {
  if (counter_ == 0xFFFFFFFFu) {
    bump_epoch();  // persisted before the first frame of the new epoch
  } else {
    ++counter_;
  }
}

template <class M>
Status Coordinator::send_radio(const M& m) {
  if (!provisioned_) return Status::not_provisioned;
  if (!epoch_ok_ || !floors_ok_) return Status::store_error;
  proto::RadioHeader h;
  h.version = proto::kRadioVersion;
  h.network_id = identity_.network_id;
  h.sender = kCoordinatorId;
  h.epoch = epoch_;
  h.counter = counter_;
  size_t len = 0;
  const Status s = radio_seal_msg(h, m, identity_.key, radio_buf_, sizeof radio_buf_, &len);
  if (s != Status::ok) return s;
  next_counter();
  const Status w = radio_.send(radio_buf_, len);
  if (w == Status::ok) count(proto::Stat::radio_tx);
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
  if (!provisioned_ || !epoch_ok_ || !floors_ok_) return;
  const size_t nodes = table_.nodes();
  const uint8_t state = state_flags();
  if (estop_) send_control(proto::RadioOp::estop, kBroadcastId, 0, 0);
  if (nodes == 0) {
    proto::RadioHeartbeat hb;
    hb.tick = tick_index_;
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
      c.tick = tick_index_;
      c.period_us = tick_period_us_;
      c.state = state;
      c.first = static_cast<uint8_t>(first);
      size_t n = nodes - first;
      if (n > proto::kRadioCmpPerFrame) n = proto::kRadioCmpPerFrame;
      c.cmp.size = static_cast<uint16_t>(n);
      for (size_t k = 0; k < n; ++k) c.cmp.data[k] = cmp_[first + k];
      (void)send_radio(c);
    }
  }
}

void Coordinator::drain_radio() {
  for (size_t i = 0; i < kMaxFramesPerPoll; ++i) {
    size_t len = 0;
    const Status s = radio_.receive(radio_buf_, sizeof radio_buf_, &len);
    if (s == Status::not_found) break;
    if (s == Status::buffer_too_small) {
      count(proto::Stat::radio_malformed);
      continue;
    }
    if (s != Status::ok) break;
    if (!provisioned_ || !floors_ok_) continue;  // no floors: every report could be a recording
    proto::RadioHeader h{};
    const uint8_t* body = nullptr;
    size_t body_len = 0;
    const Status open = radio_open(radio_buf_, len, identity_.key, identity_.network_id, &h, &body, &body_len);
    if (open == Status::bad_tag) {
      count(proto::Stat::radio_bad_tag);
      continue;
    }
    if (open != Status::ok) {
      count(proto::Stat::radio_malformed);
      continue;
    }
    if (h.sender == kCoordinatorId) continue;  // our own broadcast echoed back
    proto::RadioReport r;
    if (h.sender >= table_.modules() || h.kind != proto::RadioKind::report ||
        proto::decode(body, body_len, &r) != Status::ok) {
      count(proto::Stat::radio_malformed);
      continue;
    }
    ReplayGuard& g = guard_[h.sender];
    if (g.check(h.epoch, h.counter) != Status::ok) {
      count(proto::Stat::radio_replayed);
      continue;
    }
    // The floor must be on flash before the frame counts: a reboot right
    // after accepting an unpersisted epoch would reopen it to replays.
    if (raise_module_epoch(h.sender, h.epoch) != Status::ok) {
      count(proto::Stat::radio_malformed);
      continue;
    }
    g.accept(h.epoch, h.counter);
    count(proto::Stat::radio_rx);
    on_report(h, r);
  }
}

void Coordinator::on_report(const proto::RadioHeader& h, const proto::RadioReport& r) {
  ModuleTrack& t = track_[h.sender];
  const uint32_t late = cfg_.missing_ticks;
  const bool hearing = r.tick <= tick_index_ && tick_index_ - r.tick <= late + 1u;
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
  angle_[2u * h.sender] = r.angle_left;
  angle_[2u * h.sender + 1] = r.angle_right;
}

}  // namespace sg
