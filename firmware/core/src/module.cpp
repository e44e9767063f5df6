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
    : cfg_(cfg),
      clock_(clock),
      pwm_(pwm),
      encoder_(encoder),
      radio_(radio),
      store_(store),
      session_(store, stats_) {
  period_us_ = clamp_period(cfg_.default_period_us);
}

Status Module::begin() {
  state_ = ModuleState::disarmed;
  applied_[0] = applied_[1] = 0xFFFF;  // force the first write
  set_output(0, 0);

  // Every problem is answered with the safe choice (legs at 0, disarmed;
  // silent and deaf when identity, epoch or replay floor cannot be trusted)
  // and named in boot_note().
  Status result = Status::ok;
  boot_note_ = "";
  boot_note_sent_ = false;
  const Status id = session_.load_identity();
  if (id != Status::ok && id != Status::not_found) {
    result = Status::store_error;
    note_boot("identity record corrupt: radio off, provision again");
  }

  uint32_t latched = 0;
  const Status es = load_u32(store_, StoreKey::estop, &latched);
  if ((es == Status::ok && latched != 0) || es == Status::store_error) state_ = ModuleState::estop;
  if (es == Status::store_error) {
    // cannot tell whether a stop was latched: stay stopped until armed
    result = Status::store_error;
    note_boot("estop record corrupt: emergency stop latched");
  }

  if (session_.load_floors() != Status::ok) {
    result = Status::store_error;
    note_boot("peer epoch record corrupt: radio off until provisioned with a new key");
  }
  switch (session_.start_boot_epoch(cfg_.first_counter)) {
    case BootEpoch::fresh: break;
    case BootEpoch::record_corrupt:
      result = Status::store_error;
      note_boot("boot epoch record corrupt: radio off until provisioned with a new key");
      break;
    case BootEpoch::not_saved:
      result = Status::store_error;
      note_boot("boot epoch not saved: radio off this boot");
      break;
  }

  const uint64_t now = clock_.now_us();
  last_valid_us_ = now;
  next_report_us_ = now;
  stage_.drop();
  rows_ = ModuleRows{};
  peers_.clear();
  switch_.set = false;
  heard_peer_ = false;
  estop_until_us_ = 0;
  return result;
}

uint8_t Module::status_flags() const {
  uint8_t f = module_outputs(state_).status;
  if (encoder_fault_) f |= proto::ModuleStatusFlag::encoder_fault;
  return f;
}

void Module::note_boot(const char* text) {
  if (boot_note_[0] == '\0') boot_note_ = text;  // the first problem is the one to fix first
}

uint64_t Module::failsafe_deadline_us() const {
  // Distributed mode watches the in-neighbours, not the coordinator.
  const uint64_t last = module_outputs(state_).phase_reports ? last_peer_us_ : last_valid_us_;
  return last + hold_us();
}

void Module::set_output(uint16_t left, uint16_t right) {
  const uint16_t want[2] = {clamp_cmp(left), clamp_cmp(right)};
  for (size_t side = 0; side < 2; ++side) {
    if (applied_[side] == want[side]) continue;
    if (pwm_.set_comparator(static_cast<Side>(side), want[side]) == Status::ok) applied_[side] = want[side];
  }
}

void Module::drive_outputs() {
  switch (module_outputs(state_).legs) {
    case LegDrive::stopped: set_output(0, 0); break;
    case LegDrive::command: set_output(cmd_[0], cmd_[1]); break;
    case LegDrive::base: set_output(base_[0], base_[1]); break;
    case LegDrive::own_law: set_output(own_cmp_[0], own_cmp_[1]); break;
  }
}

void Module::handle(ModuleEvent e) {
  const ModuleState from = state_;
  const ModuleState to = module_next(from, e);
  state_ = to;
  // Entry actions: the latch on flash follows the state (the RAM state holds
  // even if the store fails); a fresh arm starts from no command, so the legs
  // wait for the next tick's values instead of resuming old ones.
  if (module_estopped(to) && !module_estopped(from)) (void)save_u32(store_, StoreKey::estop, 1);
  if (module_estopped(from) && !module_estopped(to) && e == ModuleEvent::arm) (void)save_u32(store_, StoreKey::estop, 0);
  const uint64_t now = clock_.now_us();
  // Distributed mode: the neighbours may not hear the gateway, so a stop we
  // accepted is said again under our own sender and counter.
  if (module_estopped(to) && from == ModuleState::distributed) {
    estop_until_us_ = now + cfg_.estop_rebroadcast_us;
    estop_next_us_ = now;
    rebroadcast_estop(now);
  }
  if (to == ModuleState::distributed && from != ModuleState::distributed) enter_distributed(now);
  if (from == ModuleState::distributed && to != ModuleState::distributed) switch_.set = false;
  if (to == ModuleState::armed && from != ModuleState::armed) {
    if (e == ModuleEvent::reactivate) {
      // Keep turning at the base comparators, held like a command (so the
      // fail-safe still stops the legs if no fresh command follows), rather
      // than drop to 0 until the next tick: the paper's reactivated units
      // rejoin without stopping.
      cmd_[0] = base_[0];
      cmd_[1] = base_[1];
    } else {
      cmd_[0] = cmd_[1] = 0;
    }
  }
  drive_outputs();
}

void Module::note_liveness() { last_valid_us_ = clock_.now_us(); }

void Module::poll() {
  session_.receive_each(radio_, radio_buf_, sizeof radio_buf_, kMaxFramesPerPoll,
                        [this](size_t len) { on_frame(radio_buf_, len); });
}

void Module::on_frame(const uint8_t* frame, size_t len) {
  // A module that cannot send cannot be watched by the coordinator: it does
  // not listen either, so its fail-safe keeps the legs stopped.
  if (!session_.sending()) return;
  proto::RadioHeader h{};
  const uint8_t* body = nullptr;
  size_t body_len = 0;
  if (session_.open(frame, len, &h, &body, &body_len) != Status::ok) return;
  if (h.sender != kCoordinatorId) {
    // Another module: its phase reports and estop re-broadcasts (distributed mode).
    if (h.sender < kMaxModules && h.sender != session_.device_id()) on_peer_frame(h, body, body_len);
    return;
  }
  if (session_.check(0, h) != Status::ok) return;
  // Decode completely before accepting: a frame that fails changes nothing.
  proto::RadioCommand cmd;
  proto::RadioControl ctl;
  proto::RadioHeartbeat hb;
  proto::RadioRows rows;
  proto::RadioTableSwitch sw;
  Status dec = Status::unknown_message;
  switch (h.kind) {
    case proto::RadioKind::command: dec = proto::decode(body, body_len, &cmd); break;
    case proto::RadioKind::control: dec = proto::decode(body, body_len, &ctl); break;
    case proto::RadioKind::heartbeat: dec = proto::decode(body, body_len, &hb); break;
    case proto::RadioKind::rows: dec = proto::decode(body, body_len, &rows); break;
    case proto::RadioKind::table_switch: dec = proto::decode(body, body_len, &sw); break;
    default: break;
  }
  if (dec != Status::ok) {
    stats_.count(proto::Stat::radio_malformed);
    return;
  }
  bool new_session = false;
  if (session_.accept(0, h, &new_session) != Status::ok) return;
  // See module.hpp: a new epoch of our own lets a rebooted coordinator refuse old reports.
  if (new_session) (void)session_.new_epoch();
  switch (h.kind) {
    case proto::RadioKind::command: on_command(cmd); break;
    case proto::RadioKind::control: on_control(ctl); break;
    case proto::RadioKind::heartbeat:
      last_tick_ = hb.tick;
      if (hb.state & proto::StateFlag::estop) handle(ModuleEvent::estop);
      note_liveness();
      break;
    case proto::RadioKind::rows: on_rows(rows); break;
    case proto::RadioKind::table_switch: on_switch(sw); break;
    default: break;
  }
}

void Module::on_command(const proto::RadioCommand& c) {
  last_tick_ = c.tick;
  if (c.state & proto::StateFlag::estop) handle(ModuleEvent::estop);
  const size_t first = c.first;
  const size_t end = first + c.cmp.size;
  const size_t left = 2u * session_.device_id();
  const bool has_left = left >= first && left < end;
  const bool has_right = left + 1 >= first && left + 1 < end;
  if (!has_left && !has_right) return;  // not addressed: says nothing about our liveness
  note_liveness();
  if (!module_outputs(state_).phase_reports) period_us_ = clamp_period(c.period_us);  // distributed: the rows say
  if (module_outputs(state_).takes_command) {
    if (has_left) cmd_[0] = clamp_cmp(c.cmp.data[left - first]);
    if (has_right) cmd_[1] = clamp_cmp(c.cmp.data[left + 1 - first]);
  }
  handle(ModuleEvent::command);
}

void Module::on_control(const proto::RadioControl& c) {
  if (c.target != session_.device_id() && c.target != kBroadcastId) return;
  note_liveness();
  switch (c.op) {
    case proto::RadioOp::estop: handle(ModuleEvent::estop); break;
    case proto::RadioOp::arm: handle(ModuleEvent::arm); break;
    case proto::RadioOp::reactivate: handle(ModuleEvent::reactivate); break;
    case proto::RadioOp::deactivate:
      if (!module_deactivated(state_)) {
        // The bases of the first deactivate count; repeats while deactivated change nothing.
        base_[0] = clamp_cmp(c.base_left);
        base_[1] = clamp_cmp(c.base_right);
      }
      handle(ModuleEvent::deactivate);
      break;
  }
}

void Module::update() {
  const uint64_t now = clock_.now_us();
  run_switch(now);
  if (module_outputs(state_).watchdog && now >= failsafe_deadline_us()) handle(ModuleEvent::link_timeout);
  rebroadcast_estop(now);
  if (module_outputs(state_).phase_reports) {
    // Our own tick: no coordinator tick to follow.
    if (now >= next_own_tick_us_ && session_.sending()) distributed_tick(now);
    drive_outputs();
    return;
  }
  drive_outputs();  // also retries a PWM write that failed
  if (!session_.sending() || !module_outputs(state_).reports || now < next_report_us_) return;
  next_report_us_ += cfg_.report_period_us;
  if (next_report_us_ <= now) next_report_us_ = now + cfg_.report_period_us;  // fell behind: do not burst
  send_report();
}

void Module::send_report() {
  read_angles();
  proto::RadioReport r;
  r.tick = last_tick_;
  r.sample_us = static_cast<uint32_t>(clock_.now_us());
  r.angle_left = rad_to_counts(angle_rad_[0]);
  r.angle_right = rad_to_counts(angle_rad_[1]);
  r.status = status_flags();
  size_t len = 0;
  if (session_.seal(r, radio_buf_, sizeof radio_buf_, &len) != Status::ok) return;
  if (radio_.send(radio_buf_, len) == Status::ok) stats_.count(proto::Stat::radio_tx);
}

}  // namespace sg
