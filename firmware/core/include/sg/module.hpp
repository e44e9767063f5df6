// A module: two legs, driven by the comparators the coordinator broadcasts,
// reporting their angles, guarded by a fail-safe.
//
// Safety rules:
//  - Outputs change only through PwmOutput::set_comparator with values in
//    0..TOP taken from frames whose tag and counter verified; a rejected frame
//    changes no state.
//  - Boots disarmed (legs at 0). Fail-safe: with no valid coordinator frame
//    for min(3.5 tick periods, failsafe_max_us) both legs go to 0 and stay
//    there until an explicit arm.
//  - Emergency stop (control frame, or the estop bit of a command's state)
//    is latched and persisted; only arm clears it.
//  - Deactivated (the paper's unit deactivation): runs at the base
//    comparators from the control frame, sends nothing, acts on nothing but
//    reactivate and estop. Honouring estop while deactivated deviates from
//    the paper on purpose: a stop must always stop. Commands and heartbeats
//    still count as liveness for the fail-safe.
//  - Which of these holds is one ModuleState (module_state.hpp): the legs,
//    the reports and the status flags are read from it, never weighed from
//    several flags.
//  - Distributed mode (protocol SPEC 3.3, module_dist.cpp): armed, the module
//    runs its own tick on its own clock: it broadcasts a phase report and
//    computes its two legs with the core's law from its rows of the table and
//    its in-neighbours' latest reports, extrapolated to the tick instant. The
//    fail-safe then watches its in-neighbours, not the coordinator, and an
//    estop it accepts is re-broadcast under its own sender and counter (the
//    latch deduplicates: only the first estop starts a re-broadcast).
//    Rows are staged and verified before a scheduled switch may use them; a
//    rejected part never touches the active rows.
//  - Replay protection (RadioSession): one window and persisted floor per
//    sender, the coordinator and every other module. After a reboot only coordinator epochs
//    strictly greater than the one persisted are trusted. When the
//    coordinator moves to a new epoch (it rebooted, wrapped or restarted a
//    session), the module starts a new epoch of its own too, so that the
//    coordinator, whose floor for this module is the highest epoch it
//    persisted, can refuse every report recorded before its reboot.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/hal.hpp"
#include "sg/identity.hpp"
#include "sg/law.hpp"
#include "sg/module_rows.hpp"
#include "sg/module_state.hpp"
#include "sg/neighbour_table.hpp"
#include "sg/proto/messages.hpp"
#include "sg/proto/status.hpp"
#include "sg/radio_session.hpp"
#include "sg/serial_endpoint.hpp"

namespace sg {

struct ModuleConfig {
  uint32_t report_period_us = 15000;   ///< angle report interval
  uint32_t hold_ticks_x2 = 7;          ///< fail-safe after this many half tick periods (3.5 ticks)
  uint32_t failsafe_max_us = 450000;   ///< and never later than this after the last valid frame
  uint32_t default_period_us = proto::kTickDefaultUs;  ///< tick assumed before the first command
  const char* firmware_version = "sg-core 0.1";
  proto::Role role = proto::Role::module;
  /// Radio counter of the first frame after begin(). The protocol starts at 0;
  /// reliability tests start near 2^32 to exercise the epoch bump at the wrap.
  uint32_t first_counter = 0;
  /// Distributed mode: an accepted estop is re-broadcast this long, every
  /// estop_repeat_us (the coordinator's burst, from the module).
  uint32_t estop_rebroadcast_us = 200000;
  uint32_t estop_repeat_us = 10000;
};

class Module {
 public:
  Module(const ModuleConfig& cfg, Clock& clock, PwmOutput& pwm, EncoderInput& encoder, Radio& radio, Store& store);
  Module(const Module&) = delete;
  Module& operator=(const Module&) = delete;

  /// Drives both legs to 0, loads identity, estop latch and the peer epoch,
  /// starts a new radio epoch. Unprovisioned: returns ok, stays silent and
  /// disarmed until provisioned over serial (it listens from then on; an
  /// epoch record repaired by provisioning is used from the next boot).
  /// store_error if a record is corrupt or the epoch cannot be saved.
  [[nodiscard]] Status begin();
  /// Drains the radio: verifies and acts on coordinator frames.
  void poll();
  /// Call often (every ~1 ms): sends reports, enforces the fail-safe.
  void update();
  /// Answers provisioning requests (hello, provision, get_stats) over serial;
  /// everything else is refused as unsupported.
  void on_serial(SerialLink& link);

  // ---- read-only state
  /// Provisioned, and trusted to use the radio (identity, epoch and replay
  /// floor all sound): otherwise the module is silent and deaf.
  bool provisioned() const { return session_.sending(); }
  uint8_t id() const { return session_.device_id(); }
  ModuleState state() const { return state_; }
  bool armed() const { return (module_outputs(state_).status & proto::ModuleStatusFlag::armed) != 0; }
  bool failsafe() const { return (module_outputs(state_).status & proto::ModuleStatusFlag::failsafe) != 0; }
  bool estopped() const { return module_estopped(state_); }
  bool deactivated() const { return module_deactivated(state_); }
  /// Comparator last written to the leg's PwmOutput.
  uint16_t applied_comparator(Side side) const { return applied_[static_cast<size_t>(side)]; }
  /// Tick of the last coordinator command or heartbeat accepted.
  uint32_t last_tick() const { return last_tick_; }
  /// proto::ModuleStatusFlag bits as sent in reports.
  uint8_t status_flags() const;
  uint32_t stat(proto::Stat s) const { return stats_.get(s); }
  uint32_t epoch() const { return session_.epoch(); }
  uint32_t peer_epoch() const { return session_.peer_floor(0); }
  /// Highest epoch accepted from module m and persisted (0: never heard).
  uint32_t neighbour_epoch(size_t m) const { return session_.peer_floor(1 + m); }
  /// Distributed mode: the rows in use (table_hash 0: none) and the staging.
  const ModuleRows& rows() const { return rows_; }
  uint32_t staged_hash() const { return stage_.staged_hash(); }
  const NeighbourTable& neighbours() const { return peers_; }
  /// Comparators of the last own tick of the law (distributed mode).
  uint16_t own_comparator(Side side) const { return own_cmp_[static_cast<size_t>(side)]; }
  /// Device time at which the fail-safe trips if no valid frame arrives.
  uint64_t failsafe_deadline_us() const;
  /// Why begin() chose safe defaults ("" if every record was sound): a static
  /// text, also sent once as a `log` event by the first on_serial().
  const char* boot_note() const { return boot_note_; }
  /// False once an epoch could not be persisted: the radio stays silent.
  bool epoch_persisted() const { return session_.epoch_persisted(); }

 private:
  struct SerialServer;  // module_serial.cpp: the requests a module answers

  void on_frame(const uint8_t* frame, size_t len);
  void on_command(const proto::RadioCommand& c);
  void on_control(const proto::RadioControl& c);
  /// Moves the state machine; runs the entry actions of the new state.
  void handle(ModuleEvent e);
  void note_liveness();
  void set_output(uint16_t left, uint16_t right);
  void drive_outputs();
  void send_report();
  void note_boot(const char* text);

  // distributed mode (module_dist.cpp)
  void on_peer_frame(const proto::RadioHeader& h, const uint8_t* body, size_t body_len);
  void on_rows(const proto::RadioRows& r);
  void on_switch(const proto::RadioTableSwitch& s);
  void run_switch(uint64_t now);
  void distributed_tick(uint64_t now);
  void read_angles();
  /// A phase report: angles sampled at sample_us (our clock), velocities 0 when unknown.
  void send_phase(uint64_t sample_us, uint16_t left, uint16_t right, int32_t omega_left, int32_t omega_right);
  void rebroadcast_estop(uint64_t now);
  void enter_distributed(uint64_t now);
  uint32_t hold_us() const;

  /// A scheduled table switch (radio_table_switch commit), at a local instant.
  struct PendingSwitch {
    bool set = false;
    uint32_t table_hash = 0;
    proto::NetMode mode = proto::NetMode::centralized;
    uint64_t at_us = 0;
  };

  ModuleConfig cfg_;
  Clock& clock_;
  PwmOutput& pwm_;
  EncoderInput& encoder_;
  Radio& radio_;
  Store& store_;

  StatCounters stats_;
  ModuleSession session_;
  ModuleState state_ = ModuleState::disarmed;

  uint16_t cmd_[2] = {};        ///< comparators of the last command (armed)
  uint16_t base_[2] = {};       ///< bases from the deactivate frame
  uint16_t applied_[2] = {};
  float angle_rad_[2] = {};
  bool encoder_fault_ = false;  ///< the last report found an encoder read failing
  uint32_t period_us_ = proto::kTickDefaultUs;
  uint32_t last_tick_ = 0;
  uint64_t last_valid_us_ = 0;
  uint64_t next_report_us_ = 0;
  uint8_t radio_buf_[proto::kMaxRadio] = {};

  // distributed mode
  RowsStage stage_;
  ModuleRows rows_;
  NeighbourTable peers_;
  PhaseVectors phase_ = {};
  PendingSwitch switch_;
  uint16_t own_cmp_[2] = {};
  uint16_t tick_angle_[2] = {};   ///< angles sampled at the last own tick
  int32_t omega_[2] = {};         ///< their velocity over the last own tick
  bool tick_sampled_ = false;
  uint64_t tick_sample_us_ = 0;
  uint64_t next_own_tick_us_ = 0;
  uint64_t last_peer_us_ = 0;     ///< the last valid phase report of an in-neighbour
  uint64_t estop_until_us_ = 0;   ///< re-broadcast the estop until then
  uint64_t estop_next_us_ = 0;
  bool heard_peer_ = false;       ///< accepted a frame of another module since boot (else: unheard)
  uint32_t bumped_for_[kMaxModules] = {};  ///< a peer's epoch we started a new epoch for

  const char* boot_note_ = "";
  bool boot_note_sent_ = false;
  SerialEndpoint serial_;
};

}  // namespace sg
