// The simulated world: one sg::Coordinator and N sg::Module objects (the
// unchanged firmware core) wired to plant, encoder, PWM, radio, store and
// clock models. The world owns time (one step function, SITL style):
//
//   step():  integrate every leg to the next physics boundary or the next
//            coordinator tick instant, whichever is first;
//            deliver radio frames that are due;
//            module.poll() + module.update() for every module;
//            coordinator.poll(); coordinator.tick() if its tick is due.
//
// With --radio ideal every module reports at the tick instant, right before
// the tick, through an instant lossless channel, and the commands are applied
// right after it, so the collective is exactly the discrete Kuramoto map with
// a zero-order hold (with the ideal plant).
//
// The world implements SimHooks: sim_step (lockstep time), sim_fault,
// sim_plant, sim_radio. Everything random is drawn from streams of the one
// seed, and time is integer microseconds, so runs are reproducible.
//
// The world is also the rig of the core and reliability tests: they choose
// the firmware configs and identity, can leave the coordinator unprovisioned
// or without sim hooks, let every device clock show world time, plan power
// cuts during store saves (the device dies in that save and is powered on
// again at the end of the step), power modules off and on, and reach the
// devices, the channel's test hooks and a per-tick callback.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "sg/coordinator.hpp"
#include "sg/identity.hpp"
#include "sg/module.hpp"
#include "sg/sim/encoder.hpp"
#include "sg/sim/leg_plant.hpp"
#include "sg/sim/radio_channel.hpp"
#include "sg/sim/sim_devices.hpp"

namespace sg::sim {

class FdSerialLink;

enum class PlantKind : uint8_t { realistic, ideal };

struct WorldOptions {
  size_t modules = 9;
  uint64_t seed = 1;
  PlantKind plant = PlantKind::realistic;
  double ideal_hz = 4.0;               ///< --plant ideal: leg rev/s at cmp = TOP
  RadioParams radio{};
  AirParams air{};                     ///< airtime model (off by default); its send spread is the physics step
  uint32_t tick_us = 75000;            ///< coordinator's power-on tick period
  uint32_t physics_step_us = 1000;
  EncoderSpec encoder{};               ///< realistic plant; the ideal plant uses exact angles
  bool encoder_given = false;          ///< encoder chosen explicitly (also for the ideal plant)
  MotorDesign design{};
  LegSpread spread{};
  FloorContact floor{};                ///< floor.enabled: stance-arc load on every leg
  double backbone_nm = 0.0;            ///< spring between neighbouring modules' same-side legs
  uint32_t max_clock_offset_us = 20000;///< devices power on at random offsets up to this
  uint32_t clock_drift_ppm = 0;        ///< each device clock runs fast or slow by up to this (drawn per device)
  /// Synthetic traffic standing in for a coordinator-free mode's phase
  /// broadcasts: each module sends this many frames of synthetic_bytes every
  /// tick_us of its own clock, at a phase drawn per module (0: none).
  uint32_t synthetic_frames = 0;
  uint32_t synthetic_bytes = 34;
  uint32_t report_period_us = 15000;   ///< module report interval (realistic radio)
  bool random_initial_angles = true;
  bool lockstep = true;                ///< sim_step is refused in realtime mode
  LawArithmetic law = LawArithmetic::float32;  ///< the coordinator's law (fixed: the C6's integer law)
  bool compare_laws = false;           ///< also run the other arithmetic and count the differences
  proto::NetMode start_mode = proto::NetMode::centralized;  ///< the mode a start enters (--mode)

  // For tests that use the world as their rig; the emulator leaves these alone.
  std::optional<CoordinatorConfig> coordinator_config;  ///< used as given instead of the emulator's
  std::optional<ModuleConfig> module_config;            ///< used as given instead of the emulator's
  std::optional<Identity> identity;                     ///< instead of one drawn from the seed
  bool provision_coordinator = true;     ///< false: the coordinator's store starts blank
  bool sim_hooks = true;                 ///< false: sim_* requests are refused, as on hardware
  bool device_time_is_world_time = false;///< every device clock shows world time, through reboots too
  uint64_t start_us = 0;                 ///< world time at begin()
  PowerCutPlan* power_cuts = nullptr;    ///< shared by every store (coordinator -1, module m); not counted while provisioning
};

class World final : public SimHooks {
 public:
  /// `fd_link` (optional) is the same object as `serial` when it is an fd
  /// link: the world gates its input during lockstep steps and injects
  /// corrupt_serial faults through it.
  World(const WorldOptions& opt, SerialLink& serial, FdSerialLink* fd_link);
  ~World() override;

  /// Provisions every store, powers on every device. Errors name what failed.
  [[nodiscard]] Status begin();

  /// One physics step (or up to the next tick instant).
  void step();
  /// Services the serial link with time frozen (lockstep idle); runs deferred faults.
  void idle_poll();
  /// Lockstep: ticks requested by sim_step and not yet run.
  uint64_t ticks_pending() const { return ticks_target_ - ticks_run_; }
  /// Sends the acks of completed sim_steps; returns true if one was sent.
  bool send_due_acks();
  /// Forgets the sim_steps of a host that has gone: ticks not run yet are
  /// not run, their acks are not sent, and requests are read again.
  void cancel_sim_steps();

  uint64_t now_us() const { return now_us_; }
  uint64_t ticks_run() const { return ticks_run_; }
  size_t modules() const { return slots_.size(); }
  Coordinator& coordinator() { return *coordinator_; }
  Module& module(size_t m) { return *slots_[m]->module; }
  LegPlant& leg(size_t node) { return plants_[node]; }
  SimPwm& pwm(size_t m) { return slots_[m]->pwm; }
  SimEncoderInput& encoder(size_t m) { return *slots_[m]->encoder; }
  SimStore& store(size_t m) { return slots_[m]->store; }
  SimStore& coordinator_store() { return coordinator_store_; }
  RadioChannel& radio() { return *radio_; }
  const WorldOptions& options() const { return opt_; }
  const Identity& identity() const { return identity_; }

  /// Test hooks (the faults use the same paths). A powered-off module is not
  /// stepped and its endpoint is silent until it is powered on again.
  [[nodiscard]] Status power_on_module(size_t m);
  void power_off_module(size_t m);
  bool module_powered(size_t m) const { return slots_[m]->module != nullptr; }
  [[nodiscard]] Status power_on_coordinator();
  uint32_t coordinator_boots() const { return coordinator_boots_; }
  /// Powers on the device a planned power cut killed (the world does this at
  /// the end of every step; tests that call the firmware directly call it).
  void restart_cut_device();
  /// Physics step of the following steps (ticks are still run at their instant).
  void set_physics_step_us(uint32_t us) {
    if (us > 0) opt_.physics_step_us = us;
  }
  /// Called after every coordinator tick the world runs.
  std::function<void()> on_tick;

  [[nodiscard]] Status on_sim_step(const proto::SimStep& m, uint16_t seq) override;
  [[nodiscard]] Status on_sim_fault(const proto::SimFault& m, uint16_t seq) override;
  [[nodiscard]] Status on_sim_plant(const proto::SimPlant& m, uint16_t seq) override;
  [[nodiscard]] Status on_sim_radio(const proto::SimRadio& m, uint16_t seq) override;

  /// Fault entry points shared by the protocol hooks and the command line.
  [[nodiscard]] Status fault(proto::Fault f, uint32_t target, uint32_t value);
  [[nodiscard]] Status plant_param(proto::PlantParam p, uint32_t node, double value);

 private:
  struct Slot {
    Slot(PowerCutPlan* plan, int device) : store(plan, device) {}
    SimPwm pwm;
    SimStore store;
    std::unique_ptr<SimEncoderInput> encoder;
    std::unique_ptr<SimClock> clock;
    std::unique_ptr<Module> module;
    uint64_t next_synthetic_us = 0;  // device time of its next synthetic burst
  };
  struct PendingAck {
    uint64_t at_ticks;
    uint16_t seq;
  };

  void integrate(double dt_s);
  void poll_module(size_t m);
  uint64_t next_tick_world_us() const;
  void run_tick();
  void after_coordinator_poll();
  void follow_provisioning();
  bool stalled() const { return now_us_ < stall_until_us_; }
  uint64_t power_on_offset(uint32_t device);
  int32_t clock_drift_ppb(uint32_t device) const;
  std::unique_ptr<SimClock> device_clock(uint32_t device);
  void silence_cut_device();
  void send_synthetic(size_t m);

  WorldOptions opt_;
  SerialLink& serial_;
  FdSerialLink* fd_link_;
  uint64_t now_us_ = 0;
  std::vector<LegPlant> plants_;
  std::vector<std::unique_ptr<Slot>> slots_;
  std::vector<double> spring_nm_;
  std::unique_ptr<RadioChannel> radio_;
  SimStore coordinator_store_;
  std::unique_ptr<SimClock> coordinator_clock_;
  std::unique_ptr<Coordinator> coordinator_;
  ModuleConfig module_cfg_{};
  CoordinatorConfig coordinator_cfg_{};
  Identity identity_{};
  uint32_t coordinator_saves_seen_ = 0;  // store writes already checked for a new identity

  uint64_t ticks_target_ = 0;
  uint64_t ticks_run_ = 0;
  std::vector<PendingAck> acks_;
  uint64_t min_next_tick_us_ = 0;   // guards against a coordinator that does not advance its deadline
  uint64_t stall_until_us_ = 0;
  uint64_t stall_next_slot_us_ = 0; // tick slots counted while stalled
  bool reboot_coordinator_ = false;
  bool reboot_after_stall_ = false;  // kill_coordinator: power on again when the stall ends
  uint32_t pending_corrupt_ = 0;    // corrupt_serial bytes, armed after the fault's ack
  uint32_t boots_ = 0;
  uint32_t coordinator_boots_ = 0;
};

}  // namespace sg::sim
