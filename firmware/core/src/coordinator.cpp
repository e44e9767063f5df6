// Coordinator: start-up, the control tick and the emergency stop. Serial
// requests live in coordinator_serial.cpp, tables in coordinator_table.cpp,
// radio traffic in coordinator_radio.cpp.
#include "sg/coordinator.hpp"

#include "sg/bytes.hpp"
#include "sg/fast_math.hpp"

namespace sg {

Coordinator::Coordinator(const CoordinatorConfig& cfg, Clock& clock, Radio& radio, SerialLink& serial, Store& store,
                         SimHooks* sim)
    : cfg_(cfg), clock_(clock), radio_(radio), serial_(serial), store_(store), sim_(sim) {
  tick_period_us_ = cfg_.tick_period_us;
  if (tick_period_us_ < proto::kTickMinUs || tick_period_us_ > proto::kTickMaxUs) {
    tick_period_us_ = proto::kTickDefaultUs;
  }
  table_.clear();
}

Status Coordinator::begin() {
  // Every problem found here is reported as a log event and answered with the
  // safe choice: no radio without a trustworthy identity and epoch, a latched
  // stop when the stop record is unreadable, no calibration when it is corrupt.
  Status result = Status::ok;
  const Status id = load_identity(store_, &identity_);
  provisioned_ = id == Status::ok;
  if (id == Status::not_found) send_log(proto::LogLevel::info, "not provisioned: radio off until provisioned");
  if (id != Status::ok && id != Status::not_found) {
    result = Status::store_error;
    send_log(proto::LogLevel::error, "identity record corrupt: radio off, provision again");
  }

  uint32_t latched = 0;
  const Status es = load_u32(store_, StoreKey::estop, &latched);
  estop_ = es == Status::ok ? latched != 0 : false;
  if (es == Status::store_error) {
    estop_ = true;  // cannot tell whether a stop was latched: assume it was
    result = Status::store_error;
    send_log(proto::LogLevel::error, "estop record corrupt: emergency stop latched, arm to clear");
  }

  size_t len = 0;
  const Status cs = store_.load(StoreKey::calibration, calib_, sizeof calib_, &len);
  if (cs != Status::ok || len != sizeof calib_ || calib_[0] != 1) {
    if (cs != Status::not_found) send_log(proto::LogLevel::warning, "calibration record corrupt: every curve cleared");
    fill_bytes(calib_, 0, sizeof calib_);
    calib_[0] = 1;  // record version; every entry invalid
  }

  floors_ok_ = load_module_epochs() == Status::ok;
  if (!floors_ok_) {
    result = Status::store_error;
    send_log(proto::LogLevel::error, "module epoch record corrupt: radio off until provisioned with a new key");
  }

  uint32_t boot = 0;
  const Status be = load_u32(store_, StoreKey::boot_epoch, &boot);
  if (be == Status::store_error) {
    result = Status::store_error;
    send_log(proto::LogLevel::error, "boot epoch record corrupt: radio off until provisioned with a new key");
  }
  epoch_ = boot + 1;
  counter_ = cfg_.first_counter;
  // A corrupt epoch is not replaced by a guess: a low guess would reuse old
  // epochs (their recordings would replay). The radio stays off until the
  // device is provisioned with a new identity, which restarts the count.
  epoch_ok_ = be != Status::store_error;
  if (epoch_ok_ && save_u32(store_, StoreKey::boot_epoch, epoch_) != Status::ok) {
    epoch_ok_ = false;
    result = Status::store_error;
    send_log(proto::LogLevel::error, "boot epoch not saved: radio off this boot");
  }
  // The radio stays silent without an identity, a persisted fresh epoch and
  // the replay floors (send_radio, drain_radio): an epoch that may repeat or
  // unknown floors would let recordings be replayed.

  running_ = false;
  next_tick_us_ = clock_.now_us();
  if (estop_) start_burst(proto::RadioOp::estop, kBroadcastId, 0, 0);
  return result;
}

uint8_t Coordinator::state_flags() const {
  uint8_t f = 0;
  if (running_) f |= proto::StateFlag::running;
  if (estop_) f |= proto::StateFlag::estop;
  if (learner_.running()) f |= proto::StateFlag::learner;
  if (staging_ == Staging::pending) f |= proto::StateFlag::table_pending;
  if (learner_.locked()) f |= proto::StateFlag::locked;
  return f;
}

uint32_t Coordinator::stat(proto::Stat s) const {
  const size_t i = static_cast<size_t>(s);
  return i < kStatCount ? stats_[i] : 0;
}

void Coordinator::count(proto::Stat s, uint32_t n) { stats_[static_cast<size_t>(s)] += n; }

void Coordinator::poll() {
  // Serial first: a host's estop must not wait behind radio traffic.
  uint8_t in[64];
  for (size_t budget = 0; budget < 64; ++budget) {
    const size_t n = serial_.read(in, sizeof in);
    if (n == 0) break;
    for (size_t i = 0; i < n; ++i) {
      SerialDecoder::Frame f{};
      const Status s = decoder_.push(in[i], &f);
      if (s == Status::not_found) continue;
      if (s != Status::ok) {
        count(proto::Stat::serial_errors);
        continue;
      }
      count(proto::Stat::serial_frames_rx);
      handle_frame(f.msg_id, f.seq, f.payload, f.len);
    }
  }
  drain_radio();
  run_bursts(clock_.now_us());
}

void Coordinator::enter_estop() {
  estop_ = true;
  running_ = false;
  estop_since_us_ = clock_.now_us();
  for (size_t i = 0; i < kMaxNodes; ++i) cmp_[i] = 0;
  (void)save_u32(store_, StoreKey::estop, 1);  // the RAM latch holds even if the store fails
  start_burst(proto::RadioOp::estop, kBroadcastId, 0, 0);
  run_bursts(estop_since_us_);  // the first frame goes out now, not at the next poll
}

void Coordinator::tick() {
  const uint64_t now = clock_.now_us();
  if (now >= next_tick_us_ + tick_period_us_) count(proto::Stat::tick_overruns);
  if (staging_ == Staging::pending) apply_pending_table();

  track_modules();
  const size_t nodes = table_.nodes();
  for (size_t i = 0; i < nodes; ++i) {
    // A deactivated module's last angles keep driving the others (the
    // paper's unit deactivation). A missing one's do not: its legs have
    // stopped (fail-safe) or it is gone, and a frozen phase pulling every
    // neighbour towards it breaks the synchrony of the rest (issue 8, check 4).
    const ModuleTrack& t = track_[i / 2];
    const bool missing = (node_flags_[i] & proto::NodeFlag::missing) != 0;
    if (t.heard && (t.deactivated || !missing)) {
      const SinCos sc = sincos_counts(angle_[i]);
      phase_.sin_v[i] = sc.s;
      phase_.cos_v[i] = sc.c;
    } else {
      phase_.sin_v[i] = 0.0f;  // never reported, or missing: pulls on nobody
      phase_.cos_v[i] = 0.0f;
    }
  }
  if (running_ && !estop_) {
    const size_t n_extra = learner_.extra_edges(extra_, sizeof extra_ / sizeof extra_[0]);
    compute_law(table_, phase_, extra_, n_extra, hold_base_, cmp_);
  } else {
    for (size_t i = 0; i < kMaxNodes; ++i) cmp_[i] = 0;
  }
  for (size_t i = nodes; i < kMaxNodes; ++i) cmp_[i] = 0;
  order_ = compute_order(phase_, in_order_, nodes);

  send_commands();
  if (cfg_.telemetry) send_telemetry();

  if (running_ && !estop_ && learner_.running()) {
    proto::LearnerEvent ev[Learner::kMaxEventsPerStep];
    const float err = phase_error_rad(order_, learner_.config().target_rad);
    const size_t n = learner_.step(tick_index_, tick_period_us_, err, ev, Learner::kMaxEventsPerStep);
    for (size_t k = 0; k < n; ++k) send_learner_event(ev[k]);
  }

  count(proto::Stat::ticks);
  ++tick_index_;
  next_tick_us_ += tick_period_us_;
  if (next_tick_us_ <= now) next_tick_us_ = now + tick_period_us_;  // skip missed ticks, do not burst
}

void Coordinator::track_modules() {
  const size_t modules = table_.modules();
  const uint32_t late = cfg_.missing_ticks;
  for (size_t m = 0; m < modules; ++m) {
    ModuleTrack& t = track_[m];
    if (t.fresh) t.last_report_tick = tick_index_;
    const bool missing = !t.heard || tick_index_ - t.last_report_tick > late;
    uint8_t flags = 0;
    if (!t.deactivated) flags |= proto::NodeFlag::active;
    if (!t.fresh) flags |= proto::NodeFlag::stale;
    if (missing) flags |= proto::NodeFlag::missing;
    if (t.status & proto::ModuleStatusFlag::failsafe) flags |= proto::NodeFlag::failsafe;
    for (size_t side = 0; side < 2; ++side) {
      node_flags_[2 * m + side] = flags;
      hold_base_[2 * m + side] = (t.deactivated || missing) ? 1 : 0;
      in_order_[2 * m + side] = (t.heard && !t.deactivated && !missing) ? 1 : 0;
    }
    if (t.fresh) {
      // A module that reports but does not echo our recent ticks cannot hear
      // us: most likely it rebooted and now wants a newer coordinator epoch
      // than the one we use. Bump once per module boot (bounded store writes).
      const bool hearing = t.last_heard_tick <= tick_index_ && tick_index_ - t.last_heard_tick <= late + 1;
      t.deaf_ticks = hearing ? 0 : t.deaf_ticks + 1;
      if (t.deaf_ticks > late && t.bumped_for_epoch != t.epoch_seen) {
        t.bumped_for_epoch = t.epoch_seen;
        t.deaf_ticks = 0;
        bump_epoch();
      }
      if (t.deactivated) {
        // It still talks, so it missed the deactivate frames: say it again.
        send_control(proto::RadioOp::deactivate, static_cast<uint8_t>(m), table_.base(2 * m), table_.base(2 * m + 1));
      } else if (running_ && !estop_ &&
                 (!(t.status & proto::ModuleStatusFlag::armed) || (t.status & proto::ModuleStatusFlag::estop))) {
        send_control(proto::RadioOp::arm, static_cast<uint8_t>(m), 0, 0);
      }
      t.reactivating = false;
    } else if (t.reactivating) {
      send_control(proto::RadioOp::reactivate, static_cast<uint8_t>(m), 0, 0);
    }
    t.fresh = false;
  }
  for (size_t i = 2 * modules; i < kMaxNodes; ++i) {
    node_flags_[i] = 0;
    hold_base_[i] = 1;
    in_order_[i] = 0;
  }
}

}  // namespace sg
