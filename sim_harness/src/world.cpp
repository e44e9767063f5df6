#include "sg/sim/world.hpp"

#include <cmath>

#include "sg/identity.hpp"
#include "sg/sim/fd_serial.hpp"

namespace sg::sim {
namespace {
constexpr uint8_t kAllNodes = 255;

bool finite(double v) { return std::isfinite(v); }
}  // namespace

World::World(const WorldOptions& opt, SerialLink& serial, FdSerialLink* fd_link)
    : opt_(opt), serial_(serial), fd_link_(fd_link), coordinator_store_(opt.power_cuts, -1) {}

World::~World() {
  // Firmware objects hold references to the models: destroy them first.
  coordinator_.reset();
  for (auto& s : slots_) s->module.reset();
}

std::unique_ptr<SimClock> World::device_clock(uint32_t device) {
  if (opt_.device_time_is_world_time) return std::make_unique<SimClock>(&now_us_, 0, 0);
  return std::make_unique<SimClock>(&now_us_, now_us_, power_on_offset(device), clock_drift_ppb(device));
}

int32_t World::clock_drift_ppb(uint32_t device) const {
  // A crystal's error belongs to the device: the same through every reboot.
  if (opt_.clock_drift_ppm == 0) return 0;
  const int64_t range = static_cast<int64_t>(opt_.clock_drift_ppm) * 1000;
  Rng rng(opt_.seed, RngStream::clock_drift, device);
  return static_cast<int32_t>(static_cast<int64_t>(rng.below(static_cast<uint32_t>(2 * range + 1))) - range);
}

uint64_t World::power_on_offset(uint32_t device) {
  if (opt_.max_clock_offset_us == 0) return 0;
  Rng rng(opt_.seed, RngStream::clock, device + 1024u * boots_);
  return rng.below(opt_.max_clock_offset_us + 1);
}

Status World::begin() {
  const size_t n = opt_.modules;
  // No module at all is a coordinator alone, which only tests ask for.
  if (n > proto::kMaxModules || opt_.physics_step_us == 0) return Status::bad_field;
  now_us_ = opt_.start_us;

  Rng id_rng(opt_.seed, RngStream::misc, 7);
  identity_.network_id = static_cast<uint16_t>(1 + id_rng.below(65000));
  for (uint8_t& b : identity_.key) b = static_cast<uint8_t>(id_rng.below(256));
  if (opt_.identity) identity_ = *opt_.identity;

  const LegParams nominal = nominal_leg_params(opt_.design);
  plants_.clear();
  plants_.reserve(2 * n);  // encoders keep pointers into this vector: it must never reallocate
  for (size_t node = 0; node < 2 * n; ++node) {
    if (opt_.plant == PlantKind::ideal) {
      plants_.push_back(LegPlant::ideal(opt_.ideal_hz));
    } else {
      Rng rng(opt_.seed, RngStream::plant_spread, static_cast<uint32_t>(node));
      plants_.emplace_back(spread_leg_params(nominal, opt_.spread, rng));
    }
    plants_.back().set_floor_contact(opt_.floor);
    if (opt_.random_initial_angles) {
      Rng rng(opt_.seed, RngStream::initial_angle, static_cast<uint32_t>(node));
      plants_.back().set_angle_rad(rng.uniform(0.0, 6.283185307179586));
    }
  }
  spring_nm_.assign(2 * n, 0.0);

  EncoderSpec enc = opt_.encoder;
  if (opt_.plant == PlantKind::ideal && !opt_.encoder_given) enc = EncoderSpec{EncoderKind::ideal, 0, 0.0};

  AirParams air = opt_.air;
  air.send_spread_us = opt_.physics_step_us;
  // The peers links exist in every world, so that the host can ask for
  // distributed mode at any time; they carry frames only from then on (or
  // from the start with --module-broadcast or --mode distributed).
  RadioParams radio = opt_.radio;
  radio.module_broadcast = true;
  radio_ = std::make_unique<RadioChannel>(n, radio, air, opt_.seed, &now_us_);
  radio_->set_peers_on(opt_.radio.module_broadcast || opt_.start_mode == proto::NetMode::distributed);

  module_cfg_ = ModuleConfig{};
  module_cfg_.default_period_us = opt_.tick_us;
  // Ideal radio: update() runs only at tick instants and reports every time it runs.
  module_cfg_.report_period_us = opt_.radio.ideal ? 1 : opt_.report_period_us;
  if (opt_.module_config) module_cfg_ = *opt_.module_config;

  coordinator_cfg_ = CoordinatorConfig{};
  coordinator_cfg_.role = proto::Role::emulator;
  coordinator_cfg_.device_id = static_cast<uint32_t>(0xE0000000u | (opt_.seed & 0xFFFFu));
  coordinator_cfg_.firmware_version = "syncgraph-emu 0.1";
  coordinator_cfg_.tick_period_us = opt_.tick_us;
  coordinator_cfg_.law = opt_.law;
  coordinator_cfg_.compare_laws = opt_.compare_laws;
  coordinator_cfg_.start_mode = opt_.start_mode;
  if (opt_.coordinator_config) coordinator_cfg_ = *opt_.coordinator_config;

  // Provisioning is the factory's, not part of a power-cut plan.
  PowerCutPlan* plan = opt_.power_cuts;
  const uint64_t planned_cut = plan != nullptr ? plan->cut_at : 0;
  if (plan != nullptr) plan->cut_at = UINT64_MAX;

  slots_.clear();
  for (size_t m = 0; m < n; ++m) {
    auto slot = std::make_unique<Slot>(plan, static_cast<int>(m));
    slot->encoder = std::make_unique<SimEncoderInput>(&plants_[2 * m], &plants_[2 * m + 1], enc, opt_.seed,
                                                      static_cast<uint32_t>(m));
    Identity id = identity_;
    id.device_id = static_cast<uint8_t>(m);
    Status s = save_identity(slot->store, id);
    if (s != Status::ok) return s;
    slots_.push_back(std::move(slot));
  }
  if (opt_.provision_coordinator) {
    Identity id = identity_;
    id.device_id = 0;
    Status s = save_identity(coordinator_store_, id);
    if (s != Status::ok) return s;
  }
  if (plan != nullptr) {
    plan->saves = 0;
    plan->cut_at = planned_cut;
  }
  for (size_t m = 0; m < n; ++m) {
    Status s = power_on_module(m);
    restart_cut_device();
    if (s != Status::ok && plan == nullptr) return s;
  }
  Status s = power_on_coordinator();
  restart_cut_device();
  return plan == nullptr ? s : Status::ok;  // under a plan a failed boot is the point
}

Status World::power_on_module(size_t m) {
  Slot& s = *slots_[m];
  s.module.reset();
  s.pwm.reset();  // power-on: outputs LOW until the firmware drives them
  radio_->clear_inbox_of_module(m);
  radio_->set_silent(static_cast<uint32_t>(m + 1), false);
  s.store.set_powered(true);
  s.clock = device_clock(static_cast<uint32_t>(m));
  s.module = std::make_unique<Module>(module_cfg_, *s.clock, s.pwm, *s.encoder, radio_->module(m), s.store);
  if (opt_.synthetic_frames > 0) {
    Rng rng(opt_.seed, RngStream::air, 4096u + static_cast<uint32_t>(m) + 1024u * boots_);
    s.next_synthetic_us = s.clock->now_us() + rng.below(opt_.tick_us);
  }
  return s.module->begin();
}

void World::power_off_module(size_t m) {
  Slot& s = *slots_[m];
  s.module.reset();
  radio_->clear_inbox_of_module(m);
  radio_->set_silent(static_cast<uint32_t>(m + 1), true);
}

void World::silence_cut_device() {
  // A device whose store lost power in a save is dead at once: it neither sends nor hears.
  const PowerCutPlan* plan = opt_.power_cuts;
  if (plan == nullptr || plan->cut_device == PowerCutPlan::kNoDevice) return;
  radio_->set_silent(plan->cut_device < 0 ? 0u : static_cast<uint32_t>(plan->cut_device + 1), true);
}

void World::restart_cut_device() {
  PowerCutPlan* plan = opt_.power_cuts;
  if (plan == nullptr || plan->cut_device == PowerCutPlan::kNoDevice) return;
  const int d = plan->cut_device;
  plan->cut_device = PowerCutPlan::kNoDevice;
  plan->cut_at = UINT64_MAX;  // one power cut per plan
  if (d < 0) {
    (void)power_on_coordinator();
  } else {
    (void)power_on_module(static_cast<size_t>(d));
  }
}

Status World::power_on_coordinator() {
  coordinator_.reset();
  radio_->clear_inbox_of_coordinator();
  radio_->set_silent(0, false);
  coordinator_store_.set_powered(true);
  coordinator_clock_ = device_clock(1000);
  coordinator_ = std::make_unique<Coordinator>(coordinator_cfg_, *coordinator_clock_, radio_->coordinator(), serial_,
                                               coordinator_store_, opt_.sim_hooks ? this : nullptr);
  min_next_tick_us_ = 0;
  ++coordinator_boots_;
  return coordinator_->begin();
}

void World::integrate(double dt_s) {
  if (dt_s <= 0) return;
  const size_t n = slots_.size();
  if (opt_.backbone_nm != 0.0) {
    // Elastic backbone: a torsion spring between the same-side legs of neighbouring modules.
    for (double& t : spring_nm_) t = 0.0;
    for (size_t m = 0; m + 1 < n; ++m) {
      for (size_t side = 0; side < 2; ++side) {
        const size_t a = 2 * m + side, b = 2 * (m + 1) + side;
        const double t = opt_.backbone_nm * std::sin(plants_[b].angle_rad() - plants_[a].angle_rad());
        spring_nm_[a] += t;
        spring_nm_[b] -= t;
      }
    }
  }
  for (size_t m = 0; m < n; ++m) {
    const SimPwm& pwm = slots_[m]->pwm;
    plants_[2 * m].step(dt_s, pwm.duty(Side::left), spring_nm_[2 * m]);
    plants_[2 * m + 1].step(dt_s, pwm.duty(Side::right), spring_nm_[2 * m + 1]);
  }
}

uint64_t World::next_tick_world_us() const {
  if (stalled()) return stall_next_slot_us_;
  const uint64_t t = coordinator_clock_->to_world_us(coordinator_->next_tick_us());
  return t > min_next_tick_us_ ? t : min_next_tick_us_;
}

void World::step() {
  const uint64_t tick_at = next_tick_world_us();
  if (tick_at > now_us_) {
    const uint64_t h = opt_.physics_step_us;
    uint64_t t = (now_us_ / h + 1) * h;
    if (tick_at < t) t = tick_at;  // land exactly on the tick instant
    integrate(static_cast<double>(t - now_us_) * 1e-6);
    now_us_ = t;
  }
  // else: a tick is already due (e.g. just started): run it at this very instant, not a step late.
  if (stall_until_us_ != 0 && !stalled()) {
    stall_until_us_ = 0;
    radio_->set_coordinator_cut(false);
    if (reboot_after_stall_) {
      reboot_after_stall_ = false;
      ++boots_;
      (void)power_on_coordinator();
    }
  }

  radio_->deliver_due();
  const bool ideal_radio = opt_.radio.ideal;
  for (size_t m = 0; m < slots_.size(); ++m) {
    Slot* s = slots_[m].get();
    if (s->module == nullptr) continue;  // powered off
    poll_module(m);
    silence_cut_device();
    // Distributed mode: a module runs its own tick on its own clock, so it is
    // updated every step even on the ideal radio.
    if (!ideal_radio || s->module->state() == ModuleState::distributed) s->module->update();
    silence_cut_device();
    if (opt_.synthetic_frames > 0) send_synthetic(m);
    restart_cut_device();
  }
  coordinator_->poll();
  silence_cut_device();
  after_coordinator_poll();
  if (now_us_ >= next_tick_world_us()) run_tick();
  restart_cut_device();
}

void World::send_synthetic(size_t m) {
  Slot& s = *slots_[m];
  const uint64_t now = s.clock->now_us();
  if (now < s.next_synthetic_us) return;
  s.next_synthetic_us += opt_.tick_us;
  if (s.next_synthetic_us <= now) s.next_synthetic_us = now + opt_.tick_us;
  // Zero bytes: whoever hears them rejects them (the coordinator counts them
  // as foreign frames); they are there to occupy the air.
  uint8_t frame[RadioChannel::kMaxFrame] = {};
  const size_t len = opt_.synthetic_bytes < sizeof frame ? opt_.synthetic_bytes : sizeof frame;
  for (uint32_t i = 0; i < opt_.synthetic_frames; ++i) (void)radio_->module(m).send(frame, len);
}

void World::run_tick() {
  if (stalled()) {
    // The coordinator is frozen, but lockstep time keeps its tick slots.
    stall_next_slot_us_ += coordinator_->tick_period_us();
    ++ticks_run_;
    return;
  }
  const bool ideal_radio = opt_.radio.ideal;
  if (ideal_radio) {
    // Every module samples and reports at this very instant; the channel is instant.
    for (auto& s : slots_) {
      if (s->module != nullptr) s->module->update();
    }
    coordinator_->poll();
  }
  coordinator_->tick();
  silence_cut_device();
  ++ticks_run_;
  if (on_tick) on_tick();
  const uint64_t next = coordinator_clock_->to_world_us(coordinator_->next_tick_us());
  min_next_tick_us_ = next > now_us_ ? 0 : now_us_ + coordinator_->tick_period_us();
  if (ideal_radio) {
    // Commands take effect at the tick instant: a zero-order hold.
    for (size_t m = 0; m < slots_.size(); ++m) {
      if (slots_[m]->module != nullptr) poll_module(m);
    }
  }
}

void World::follow_provisioning() {
  // On hardware each module is provisioned over its own USB cable. The
  // emulator has one serial link, so provisioning the coordinator with a new
  // network provisions the whole simulated collective the same way (each
  // module keeps its id) and power-cycles the modules so they load it.
  if (coordinator_store_.saves() == coordinator_saves_seen_) return;
  coordinator_saves_seen_ = coordinator_store_.saves();
  Identity now{};
  if (load_identity(coordinator_store_, &now) != Status::ok) return;
  bool same = now.network_id == identity_.network_id;
  for (size_t i = 0; i < kKeyBytes; ++i) same = same && now.key[i] == identity_.key[i];
  if (same) return;
  identity_.network_id = now.network_id;
  for (size_t i = 0; i < kKeyBytes; ++i) identity_.key[i] = now.key[i];
  for (size_t m = 0; m < slots_.size(); ++m) {
    Identity id = identity_;
    id.device_id = static_cast<uint8_t>(m);
    if (save_identity(slots_[m]->store, id) == Status::ok) (void)power_on_module(m);
  }
}

void World::after_coordinator_poll() {
  follow_provisioning();
  // The modules start hearing each other once the coordinator asks for
  // distributed mode, and keep doing so (also when it is gone).
  const RunState rs = coordinator_->run_state();
  if (rs == RunState::distributing || rs == RunState::distributed) radio_->set_peers_on(true);
  if (pending_corrupt_ > 0 && fd_link_ != nullptr) {
    fd_link_->corrupt_next(pending_corrupt_, opt_.seed ^ now_us_);
    pending_corrupt_ = 0;
  }
  if (reboot_coordinator_) {
    reboot_coordinator_ = false;
    (void)power_on_coordinator();
  }
}

void World::idle_poll() {
  if (fd_link_ != nullptr) fd_link_->set_gate(true);
  coordinator_->poll();
  after_coordinator_poll();
  // Frames the request caused (control, arm) reach the modules at this instant, not a step later.
  radio_->deliver_due();
  for (size_t m = 0; m < slots_.size(); ++m) {
    if (slots_[m]->module != nullptr) poll_module(m);
  }
}

void World::poll_module(size_t m) {
  // A poll with nothing in the module's inbox reads nothing and changes
  // nothing; the world runs one per module per physics step, so skipping the
  // empty ones saves most of them.
  if (radio_->inbox_size(static_cast<uint32_t>(m + 1)) == 0) return;
  slots_[m]->module->poll();
}

bool World::send_due_acks() {
  bool sent = false;
  while (!acks_.empty() && acks_.front().at_ticks <= ticks_run_) {
    (void)coordinator_->send_ack(acks_.front().seq);
    acks_.erase(acks_.begin());
    sent = true;
  }
  return sent;
}

void World::cancel_sim_steps() {
  ticks_target_ = ticks_run_;
  acks_.clear();
  if (fd_link_ != nullptr) fd_link_->set_gate(true);
}

Status World::on_sim_step(const proto::SimStep& m, uint16_t seq) {
  if (!opt_.lockstep) return Status::bad_state;
  ticks_target_ += m.ticks;
  acks_.push_back(PendingAck{ticks_target_, seq});
  // Nothing more is read from the host until these ticks ran (deterministic request timing).
  if (fd_link_ != nullptr && ticks_pending() > 0) fd_link_->set_gate(false);
  return Status::ok;
}

Status World::on_sim_fault(const proto::SimFault& m, uint16_t) { return fault(m.fault, m.target, m.value); }

Status World::on_sim_plant(const proto::SimPlant& m, uint16_t) { return plant_param(m.param, m.node, m.value); }

Status World::on_sim_radio(const proto::SimRadio& m, uint16_t) {
  const double loss = m.loss, burst = m.burst_len, dup = m.duplicate, reorder = m.reorder;
  if (!finite(loss) || loss < 0 || loss > 1) return Status::bad_field;
  if (!finite(burst) || burst < 1) return Status::bad_field;
  if (!finite(dup) || dup < 0 || dup > 1) return Status::bad_field;
  if (!finite(reorder) || reorder < 0 || reorder > 1) return Status::bad_field;
  if (m.latency_us > 10000000u || m.jitter_us > 10000000u) return Status::bad_field;
  RadioParams p = radio_->params();
  p.ideal = false;
  p.loss = loss;
  p.burst_len = burst;
  p.latency_us = m.latency_us;
  p.jitter_us = m.jitter_us;
  p.duplicate = dup;
  p.reorder = reorder;
  radio_->set_params(p);
  return Status::ok;
}

Status World::fault(proto::Fault f, uint32_t target, uint32_t value) {
  const size_t n = slots_.size();
  const bool module_ok = target < n;
  const bool node_ok = target < 2 * n;
  switch (f) {
    case proto::Fault::cut_link:
    case proto::Fault::restore_link:
      if (!module_ok) return Status::bad_module;
      radio_->set_cut(target, f == proto::Fault::cut_link);
      return Status::ok;
    case proto::Fault::stall_coordinator:
      if (!stalled()) stall_next_slot_us_ = next_tick_world_us();
      stall_until_us_ = now_us_ + value;
      radio_->set_coordinator_cut(value > 0);
      return Status::ok;
    case proto::Fault::kill_coordinator:
      // Off the air and frozen like a stall, then a cold start (RAM lost).
      // The serial link stays so that lockstep time can still be driven.
      if (value == 0) return Status::bad_field;
      if (!stalled()) stall_next_slot_us_ = next_tick_world_us();
      stall_until_us_ = now_us_ + value;
      radio_->set_coordinator_cut(true);
      reboot_after_stall_ = true;
      return Status::ok;
    case proto::Fault::corrupt_serial:
      if (fd_link_ == nullptr) return Status::unsupported;
      // Starts after this request's ack has been written: the ack itself stays intact.
      pending_corrupt_ += value;
      return Status::ok;
    case proto::Fault::reboot_module:
      if (!module_ok) return Status::bad_module;
      ++boots_;
      return power_on_module(target);
    case proto::Fault::reboot_coordinator:
      ++boots_;
      reboot_coordinator_ = true;  // after poll() returns: the coordinator is inside poll() now
      return Status::ok;
    case proto::Fault::encoder_off:
    case proto::Fault::encoder_stuck:
    case proto::Fault::encoder_garbage:
    case proto::Fault::encoder_ok: {
      if (!node_ok) return Status::bad_field;
      const EncoderFault e = f == proto::Fault::encoder_off       ? EncoderFault::off
                             : f == proto::Fault::encoder_stuck   ? EncoderFault::stuck
                             : f == proto::Fault::encoder_garbage ? EncoderFault::garbage
                                                                  : EncoderFault::none;
      slots_[target / 2]->encoder->leg(target % 2 ? Side::right : Side::left).set_fault(e);
      return Status::ok;
    }
  }
  return Status::bad_field;
}

Status World::plant_param(proto::PlantParam p, uint32_t node, double value) {
  const size_t nodes = plants_.size();
  if (!finite(value)) return Status::bad_field;
  const bool all = node == kAllNodes;
  if (!all && node >= nodes && p != proto::PlantParam::floor_contact && p != proto::PlantParam::encoder_noise_rad) {
    return Status::bad_field;
  }
  switch (p) {
    case proto::PlantParam::speed_scale:
      if (value < 0 || value > 100) return Status::bad_field;
      for (size_t i = 0; i < nodes; ++i) {
        if (all || i == node) plants_[i].set_speed_scale(value);
      }
      return Status::ok;
    case proto::PlantParam::load_torque:
      if (value < 0 || value > 10) return Status::bad_field;
      for (size_t i = 0; i < nodes; ++i) {
        if (all || i == node) plants_[i].set_extra_load_nm(value);
      }
      return Status::ok;
    case proto::PlantParam::floor_contact: {
      if (value != 0.0 && value != 1.0) return Status::bad_field;
      for (auto& leg : plants_) {
        FloorContact c = leg.floor_contact();
        c.enabled = value == 1.0;
        leg.set_floor_contact(c);
      }
      return Status::ok;
    }
    case proto::PlantParam::encoder_noise_rad:
      if (value < 0 || value > 10) return Status::bad_field;
      for (auto& s : slots_) {
        s->encoder->leg(Side::left).set_noise_rad(value);
        s->encoder->leg(Side::right).set_noise_rad(value);
      }
      return Status::ok;
  }
  return Status::bad_field;
}

}  // namespace sg::sim
