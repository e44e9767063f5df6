// Module state machine: radio frames in, comparators out, reports back, and
// the fail-safe. See module.hpp for the safety rules this file implements.
#include "sg/module.hpp"

#include "sg/bytes.hpp"
#include "sg/fast_math.hpp"

namespace sg {
namespace {

constexpr size_t kMaxFramesPerPoll = 32;  // bounds the time one poll() can take

uint16_t clamp_cmp(uint16_t v) { return v > kTop ? kTop : v; }

uint32_t clamp_period(uint32_t p) {
  if (p < proto::kTickMinUs) return proto::kTickMinUs;
  if (p > proto::kTickMaxUs) return proto::kTickMaxUs;
  return p;
}

}  // namespace

Module::Module(const ModuleConfig& cfg, Clock& clock, PwmOutput& pwm, EncoderInput& encoder, Radio& radio,
               Store& store)
    : cfg_(cfg), clock_(clock), pwm_(pwm), encoder_(encoder), radio_(radio), store_(store) {
  period_us_ = clamp_period(cfg_.default_period_us);
}

Status Module::begin() {
  armed_ = false;
  failsafe_ = false;
  deactivated_ = false;
  have_command_ = false;
  applied_[0] = applied_[1] = 0xFFFF;  // force the first write
  set_output(0, 0);

  // Every problem is answered with the safe choice (legs at 0, disarmed;
  // silent and deaf when identity, epoch or replay floor cannot be trusted)
  // and named in boot_note().
  Status result = Status::ok;
  boot_note_ = "";
  boot_note_sent_ = false;
  const Status id = load_identity(store_, &identity_);
  provisioned_ = id == Status::ok;
  if (id != Status::ok && id != Status::not_found) {
    result = Status::store_error;
    note_boot("identity record corrupt: radio off, provision again");
  }

  uint32_t latched = 0;
  const Status es = load_u32(store_, StoreKey::estop, &latched);
  estop_ = es == Status::ok ? latched != 0 : false;
  if (es == Status::store_error) {
    estop_ = true;  // cannot tell: stay stopped until armed
    result = Status::store_error;
    note_boot("estop record corrupt: emergency stop latched");
  }

  guard_ = ReplayGuard{};
  floor_ok_ = true;
  const Status pe = load_u32(store_, StoreKey::peer_epoch, &peer_epoch_);
  if (pe == Status::ok) {
    guard_.reset_floor(peer_epoch_ + 1);  // only strictly newer coordinator sessions
  } else {
    peer_epoch_ = 0;
    if (pe != Status::not_found) {
      result = Status::store_error;
      floor_ok_ = false;
      note_boot("peer epoch record corrupt: radio off until provisioned with a new key");
    }
  }

  uint32_t boot = 0;
  const Status be = load_u32(store_, StoreKey::boot_epoch, &boot);
  if (be == Status::store_error) {
    result = Status::store_error;
    note_boot("boot epoch record corrupt: radio off until provisioned with a new key");
  }
  epoch_ = boot + 1;
  counter_ = cfg_.first_counter;
  // A corrupt epoch is not replaced by a guess (a low guess reuses old
  // epochs): radio off until provisioned with a new identity.
  epoch_ok_ = be != Status::store_error;
  if (epoch_ok_ && save_u32(store_, StoreKey::boot_epoch, epoch_) != Status::ok) {
    epoch_ok_ = false;
    result = Status::store_error;
    note_boot("boot epoch not saved: radio off this boot");
  }
  // Never transmit with an epoch that may repeat, never listen without a floor.
  if (!epoch_ok_ || !floor_ok_) provisioned_ = false;

  const uint64_t now = clock_.now_us();
  last_valid_us_ = now;
  next_report_us_ = now;
  return result;
}

uint8_t Module::status_flags() const {
  uint8_t f = 0;
  if (armed_) f |= proto::ModuleStatusFlag::armed;
  if (failsafe_) f |= proto::ModuleStatusFlag::failsafe;
  if (estop_) f |= proto::ModuleStatusFlag::estop;
  if (encoder_fault_) f |= proto::ModuleStatusFlag::encoder_fault;
  return f;
}

uint32_t Module::stat(proto::Stat s) const {
  const size_t i = static_cast<size_t>(s);
  return i < kStatCount ? stats_[i] : 0;
}

void Module::count(proto::Stat s) { ++stats_[static_cast<size_t>(s)]; }

void Module::note_boot(const char* text) {
  if (boot_note_[0] == '\0') boot_note_ = text;  // the first problem is the one to fix first
}

void Module::start_epoch() {
  ++epoch_;
  counter_ = 0;
  // Persisted before the first frame of the new epoch; if that fails the
  // epoch could repeat after a reboot, so the radio goes silent instead.
  if (save_u32(store_, StoreKey::boot_epoch, epoch_) != Status::ok) epoch_ok_ = false;
}

uint64_t Module::failsafe_deadline_us() const {
  uint64_t hold = static_cast<uint64_t>(period_us_) * cfg_.hold_ticks_x2 / 2;
  if (hold > cfg_.failsafe_max_us) hold = cfg_.failsafe_max_us;
  return last_valid_us_ + hold;
}

void Module::set_output(uint16_t left, uint16_t right) {
  const uint16_t want[2] = {clamp_cmp(left), clamp_cmp(right)};
  for (size_t side = 0; side < 2; ++side) {
    if (applied_[side] == want[side]) continue;
    if (pwm_.set_comparator(static_cast<Side>(side), want[side]) == Status::ok) applied_[side] = want[side];
  }
}

void Module::drive_outputs() {
  if (estop_ || failsafe_ || !armed_) {
    set_output(0, 0);
  } else if (deactivated_) {
    set_output(base_[0], base_[1]);
  } else if (have_command_) {
    set_output(cmd_[0], cmd_[1]);
  } else {
    set_output(0, 0);
  }
}

void Module::latch_estop() {
  // A stop also disarms: the module then reports "not armed", which is what
  // makes the coordinator repeat its arm after the host clears the stop. An
  // armed-and-stopped module whose arm frames were all lost would otherwise
  // stay stopped for good (issue 8, check 2: 12 of 9000 modules at 30 % loss).
  armed_ = false;
  if (!estop_) {
    estop_ = true;
    (void)save_u32(store_, StoreKey::estop, 1);  // the RAM latch holds even if the store fails
  }
  have_command_ = false;
  drive_outputs();
}

void Module::note_liveness() { last_valid_us_ = clock_.now_us(); }

void Module::poll() {
  for (size_t i = 0; i < kMaxFramesPerPoll; ++i) {
    size_t len = 0;
    const Status s = radio_.receive(radio_buf_, sizeof radio_buf_, &len);
    if (s == Status::not_found) break;
    if (s == Status::buffer_too_small) {
      count(proto::Stat::radio_malformed);
      continue;
    }
    if (s != Status::ok) break;
    on_frame(radio_buf_, len);
  }
}

void Module::on_frame(const uint8_t* frame, size_t len) {
  if (!provisioned_) return;
  proto::RadioHeader h{};
  const uint8_t* body = nullptr;
  size_t body_len = 0;
  const Status open = radio_open(frame, len, identity_.key, identity_.network_id, &h, &body, &body_len);
  if (open == Status::bad_tag) {
    count(proto::Stat::radio_bad_tag);
    return;
  }
  if (open != Status::ok) {
    count(proto::Stat::radio_malformed);
    return;
  }
  if (h.sender != kCoordinatorId) return;  // another module's report: normal traffic, not for us
  if (guard_.check(h.epoch, h.counter) != Status::ok) {
    count(proto::Stat::radio_replayed);
    return;
  }
  // Decode completely before accepting: a frame that fails changes nothing.
  proto::RadioCommand cmd;
  proto::RadioControl ctl;
  proto::RadioHeartbeat hb;
  Status dec = Status::unknown_message;
  switch (h.kind) {
    case proto::RadioKind::command: dec = proto::decode(body, body_len, &cmd); break;
    case proto::RadioKind::control: dec = proto::decode(body, body_len, &ctl); break;
    case proto::RadioKind::heartbeat: dec = proto::decode(body, body_len, &hb); break;
    default: break;
  }
  if (dec != Status::ok) {
    count(proto::Stat::radio_malformed);
    return;
  }
  if (h.epoch > peer_epoch_) {
    // The floor goes to flash before the frame counts: after a reboot every
    // frame of this epoch must be refused, which needs it persisted.
    if (save_u32(store_, StoreKey::peer_epoch, h.epoch) != Status::ok) {
      count(proto::Stat::radio_malformed);
      return;
    }
    peer_epoch_ = h.epoch;
  }
  const bool new_session = guard_.has_last() && h.epoch > guard_.last_epoch();
  guard_.accept(h.epoch, h.counter);
  count(proto::Stat::radio_rx);
  if (new_session) start_epoch();  // see module.hpp: lets a rebooted coordinator refuse old reports
  switch (h.kind) {
    case proto::RadioKind::command: on_command(cmd); break;
    case proto::RadioKind::control: on_control(ctl); break;
    case proto::RadioKind::heartbeat:
      last_tick_ = hb.tick;
      if (hb.state & proto::StateFlag::estop) latch_estop();
      note_liveness();
      break;
    default: break;
  }
}

void Module::on_command(const proto::RadioCommand& c) {
  last_tick_ = c.tick;
  if (c.state & proto::StateFlag::estop) latch_estop();
  const size_t first = c.first;
  const size_t end = first + c.cmp.size;
  const size_t left = 2u * identity_.device_id;
  const bool has_left = left >= first && left < end;
  const bool has_right = left + 1 >= first && left + 1 < end;
  if (!has_left && !has_right) return;  // not addressed: says nothing about our liveness
  note_liveness();
  period_us_ = clamp_period(c.period_us);
  if (deactivated_ || estop_ || failsafe_ || !armed_) return;
  if (has_left) cmd_[0] = clamp_cmp(c.cmp.data[left - first]);
  if (has_right) cmd_[1] = clamp_cmp(c.cmp.data[left + 1 - first]);
  have_command_ = true;
  drive_outputs();
}

void Module::on_control(const proto::RadioControl& c) {
  if (c.target != identity_.device_id && c.target != kBroadcastId) return;
  note_liveness();
  if (c.op == proto::RadioOp::estop) {
    latch_estop();
    return;
  }
  if (deactivated_) {
    if (c.op == proto::RadioOp::reactivate) {
      // Keep turning at the base comparators, held like a command (so the
      // fail-safe still stops the legs if no fresh command follows), rather
      // than resume an old command or drop to 0 until the next tick: the
      // paper's reactivated units rejoin without stopping.
      deactivated_ = false;
      cmd_[0] = base_[0];
      cmd_[1] = base_[1];
      have_command_ = true;
      note_liveness();
      drive_outputs();
    }
    return;
  }
  switch (c.op) {
    case proto::RadioOp::deactivate:
      deactivated_ = true;
      base_[0] = clamp_cmp(c.base_left);
      base_[1] = clamp_cmp(c.base_right);
      break;
    case proto::RadioOp::arm:
      if (estop_) (void)save_u32(store_, StoreKey::estop, 0);
      estop_ = false;
      failsafe_ = false;
      armed_ = true;
      break;
    default: break;
  }
  drive_outputs();
}

void Module::update() {
  const uint64_t now = clock_.now_us();
  if ((armed_ || deactivated_) && !failsafe_ && now >= failsafe_deadline_us()) {
    failsafe_ = true;
    armed_ = false;
    have_command_ = false;
    cmd_[0] = cmd_[1] = 0;
  }
  drive_outputs();  // also retries a PWM write that failed
  if (!provisioned_ || deactivated_ || now < next_report_us_) return;
  next_report_us_ += cfg_.report_period_us;
  if (next_report_us_ <= now) next_report_us_ = now + cfg_.report_period_us;  // fell behind: do not burst
  send_report();
}

void Module::send_report() {
  if (!epoch_ok_) return;
  bool fault = false;
  for (size_t side = 0; side < 2; ++side) {
    float a = 0.0f;
    if (encoder_.read_angle(static_cast<Side>(side), &a) == Status::ok && is_finite(a)) {
      angle_rad_[side] = a;
    } else {
      fault = true;  // report the last good angle and say so
    }
  }
  encoder_fault_ = fault;
  proto::RadioReport r;
  r.tick = last_tick_;
  r.sample_us = static_cast<uint32_t>(clock_.now_us());
  r.angle_left = rad_to_counts(angle_rad_[0]);
  r.angle_right = rad_to_counts(angle_rad_[1]);
  r.status = status_flags();
  proto::RadioHeader h;
  h.version = proto::kRadioVersion;
  h.network_id = identity_.network_id;
  h.sender = identity_.device_id;
  h.epoch = epoch_;
  h.counter = counter_;
  size_t len = 0;
  if (radio_seal_msg(h, r, identity_.key, radio_buf_, sizeof radio_buf_, &len) != Status::ok) return;
  if (counter_ == 0xFFFFFFFFu) {
    start_epoch();  // wrap: a new epoch, persisted before it is used
  } else {
    ++counter_;
  }
  if (radio_.send(radio_buf_, len) == Status::ok) count(proto::Stat::radio_tx);
}

}  // namespace sg
