// The coordinator: answers the host over the serial link, runs the control
// tick (graph table -> law -> radio commands -> telemetry -> learner), tracks
// every module by its radio reports and owns the emergency stop.
//
// Threading: begin/poll/tick/send_ack are called from one task. The caller
// loops { poll(); if (clock.now_us() >= next_tick_us()) tick(); } and should
// call poll() at least every ~5 ms (emergency-stop and control frames are
// repeated from poll(), not only once per tick).
//
// Reply rules: every request gets exactly one reply (its reply message, ack
// or nack) with the request's seq, except sim_step, whose ack the world sends
// through send_ack() after running the ticks. A nack carries a Status, the
// index of the offending item (0xFFFF if none) and a short reason; nothing is
// changed by a refused request.
//
// Distributed mode (protocol SPEC 3.3, coordinator_gateway.cpp): the
// coordinator becomes a gateway. It pushes every module its rows, schedules
// one switch for all of them once every module reports the rows staged (or
// aborts the push everywhere), relays telemetry built from the phase reports
// it hears, marks modules that run another table as out of date, and keeps
// the estop. It sends no commands: losing it changes nothing for the modules.
//
// State: whether the law runs is one RunState (coordinator_state.hpp), moved
// only by coordinator_run_next(); the radio's security is the RadioSession,
// the serial link's framing and handshake the SerialEndpoint, table transfer
// the TableStage. Requests reach these through methods.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/calibration.hpp"
#include "sg/config.hpp"
#include "sg/coordinator_state.hpp"
#include "sg/graph_table.hpp"
#include "sg/hal.hpp"
#include "sg/identity.hpp"
#include "sg/law.hpp"
#include "sg/law_engine.hpp"
#include "sg/learner.hpp"
#include "sg/module_rows.hpp"
#include "sg/neighbour_table.hpp"
#include "sg/order.hpp"
#include "sg/proto/messages.hpp"
#include "sg/proto/status.hpp"
#include "sg/radio_session.hpp"
#include "sg/serial_endpoint.hpp"
#include "sg/table_stage.hpp"

namespace sg {

struct CoordinatorConfig {
  proto::Role role = proto::Role::coordinator;  ///< emulator sets Role::emulator
  uint32_t device_id = 0;                       ///< serial number shown in info
  const char* firmware_version = "sg-core 0.1"; ///< static string, at most 24 bytes used
  uint32_t tick_period_us = proto::kTickDefaultUs;
  uint16_t missing_ticks = 4;                   ///< a module silent for more ticks is missing
  uint32_t repeat_interval_us = 10000;          ///< spacing of repeated estop/control frames
  uint32_t estop_burst_us = 200000;             ///< estop frames repeated from poll() this long
  uint8_t control_repeats = 6;                  ///< deactivate/reactivate/arm frames per request
  /// Copies of each tick's command frames, sent back to back, each with its
  /// own counter. With one copy a module misses a tick with the frame loss p
  /// and trips its fail-safe after 4 misses in a row; with two, p^2 per tick
  /// under independent loss, which keeps a lossy collective in sync.
  uint8_t command_copies = 2;
  bool telemetry = true;                        ///< emit a telemetry event every tick
  /// Radio counter of the first frame after begin(). The protocol starts at 0;
  /// reliability tests start near 2^32 to exercise the epoch bump at the wrap.
  uint32_t first_counter = 0;
  /// The law's arithmetic; the integer law exists only in builds that hold it
  /// (SG_HAS_FIXED_LAW), elsewhere begin() keeps the float law and says so.
  LawArithmetic law = capacity::kActive.law;
  /// Also run the other arithmetic every tick and record how far the two
  /// differ (law_comparison()); a diagnostic for the emulator.
  bool compare_laws = false;
  /// Distributed mode: gateway ticks a push of rows may take before it is
  /// aborted everywhere, the switch instant in ticks ahead of the last
  /// module's staging, copies of each switch frame (one every
  /// repeat_interval_us), and rows frames sent per gateway tick at most.
  uint16_t push_timeout_ticks = 40;
  uint8_t switch_lead_ticks = 3;
  uint8_t switch_copies = 6;
  uint16_t rows_frames_per_tick = 24;
  /// The mode a start enters (run_control distributed / centralized change
  /// it; RAM only, this after every boot).
  proto::NetMode start_mode = proto::NetMode::centralized;
};

/// Simulation-only requests, implemented by the emulator's world. On
/// hardware none is installed and these requests are refused as unsupported.
/// Return ok to accept: for sim_step the world then owns the reply and calls
/// Coordinator::send_ack(seq) after the ticks ran; for the others the
/// coordinator acks immediately. A non-ok return is sent as a nack.
/// A reboot_coordinator fault must be carried out after poll() returns.
class SimHooks {
 public:
  virtual ~SimHooks() = default;
  [[nodiscard]] virtual Status on_sim_step(const proto::SimStep& m, uint16_t seq) = 0;
  [[nodiscard]] virtual Status on_sim_fault(const proto::SimFault& m, uint16_t seq) = 0;
  [[nodiscard]] virtual Status on_sim_plant(const proto::SimPlant& m, uint16_t seq) = 0;
  [[nodiscard]] virtual Status on_sim_radio(const proto::SimRadio& m, uint16_t seq) = 0;
};

class Coordinator {
 public:
  Coordinator(const CoordinatorConfig& cfg, Clock& clock, Radio& radio, SerialLink& serial, Store& store,
              SimHooks* sim = nullptr);
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  /// Loads identity, estop latch, calibration and the per-module replay
  /// floors from the store and starts a new radio epoch (persisted +1).
  /// Without an identity the coordinator still answers serial requests (so it
  /// can be provisioned) but keeps the radio silent and refuses start.
  /// store_error if a record is corrupt or the epoch cannot be saved; each
  /// such problem is also sent to the host as a `log` event naming the
  /// record and what the coordinator does instead (safe defaults).
  [[nodiscard]] Status begin();
  /// Drains serial and radio input, answers requests, repeats urgent frames.
  void poll();
  /// Device time at which tick() should run next.
  uint64_t next_tick_us() const { return ticks_.next_us; }
  /// One control tick (see file comment). Safe to call at any time.
  void tick();
  /// Sends an ack with this seq (used by the world after sim_step).
  [[nodiscard]] Status send_ack(uint16_t seq);
  /// Sends a nack (used by the world if a sim_step cannot finish).
  [[nodiscard]] Status send_nack(uint16_t seq, Status status, uint16_t detail, const char* reason);

  // ---- read-only state for the emulator, the ESP32 glue and tests
  bool provisioned() const { return session_.provisioned(); }
  RunState run_state() const { return run_; }
  bool running() const { return run_ == RunState::running || run_ == RunState::distributing || run_ == RunState::distributed; }
  /// Distributed mode (the modules run the law; this is a gateway).
  bool distributed() const { return run_ == RunState::distributed; }
  /// Modules whose phase reports show another table than ours (bit m).
  uint64_t out_of_date_modules() const { return out_of_date_; }
  /// The mode the next start enters.
  proto::NetMode start_mode() const { return start_mode_; }
  /// Hash of the rows being pushed (0: no push in progress).
  uint32_t push_hash() const { return push_.hash; }
  bool estopped() const { return run_ == RunState::estopped; }
  bool fingerprint_locked() const { return host_.locked(); }
  bool table_pending() const { return tables_.pending(); }
  uint8_t state_flags() const;
  uint32_t tick_index() const { return ticks_.index; }
  uint32_t tick_period_us() const { return ticks_.period_us; }
  uint32_t table_hash() const { return table_.hash(); }
  uint8_t module_count() const { return table_.modules(); }
  uint16_t node_count() const { return table_.nodes(); }
  const GraphTable& table() const { return table_; }
  /// Comparator sent for the node in the last tick (0 outside the table).
  uint16_t comparator(size_t node) const { return node < kMaxNodes ? nodes_.cmp[node] : 0; }
  /// Latest angle of the node, ANGLE_COUNTS units.
  uint16_t angle_counts(size_t node) const { return node < kMaxNodes ? nodes_.angle[node] : 0; }
  /// proto::NodeFlag bits of the node as of the last tick.
  uint8_t node_flags(size_t node) const { return node < kMaxNodes ? nodes_.flags[node] : 0; }
  bool module_deactivated(size_t m) const { return m < kMaxModules && track_[m].deactivated; }
  /// proto::ModuleStatusFlag bits of the module's latest report.
  uint8_t module_status(size_t m) const { return m < kMaxModules ? track_[m].status : 0; }
  uint32_t stat(proto::Stat s) const { return stats_.get(s); }
  uint32_t epoch() const { return session_.epoch(); }
  /// False once an epoch could not be persisted: the radio stays silent (an
  /// unpersisted epoch could repeat after a reboot) until the next begin().
  bool epoch_persisted() const { return session_.epoch_persisted(); }
  /// False when the module epoch record was corrupt at boot: radio off until provisioned again.
  bool replay_floors_known() const { return session_.floors_known(); }
  /// Highest radio epoch accepted from module m and persisted (0: never heard).
  uint32_t module_epoch_floor(size_t m) const { return session_.peer_floor(m); }
  const OrderParams& order() const { return order_; }
  const Learner& learner() const { return learner_; }
  LawArithmetic law_arithmetic() const { return law_.arithmetic(); }
  const LawComparison& law_comparison() const { return law_.comparison(); }
  /// The host's re-arm policy: a fail-safe of at most this many ms is followed
  /// by an arm from the coordinator while running; 0 (the default) never.
  uint32_t rearm_max_failsafe_ms() const { return rearm_max_failsafe_ms_; }

 private:
  struct ModuleTrack {
    bool heard = false;          ///< a report arrived since boot
    bool fresh = false;          ///< a report arrived since the last tick
    bool deactivated = false;
    bool reactivating = false;   ///< reactivate sent, no report seen yet
    bool host_arm_pending = false; ///< the host armed; this module has not reported armed since
    bool halted = false;           ///< seen in fail-safe or silent, not yet back to a plain report
    uint8_t status = 0;
    uint32_t last_report_tick = 0;
    uint32_t epoch_seen = 0;     ///< the module's radio epoch last accepted
    uint32_t deaf_ticks = 0;     ///< consecutive ticks its reports show it does not hear us
    uint32_t bumped_for_epoch = 0;
    uint16_t report_tick_lag = 0;
    uint32_t last_heard_tick = 0; ///< our tick echoed in its latest report
    uint64_t halted_since_us = 0;  ///< its last report before that (or the first, if that shows the fail-safe)
    uint64_t last_report_us = 0;   ///< device time of the tick that took its latest report
    uint32_t staged_hash = 0;      ///< rows it reports staged (distributed-mode push)
    uint32_t running_hash = 0;     ///< table its phase reports say it runs (0: centralized)
  };

  /// A push of rows in progress (hash 0: none).
  struct Push {
    uint32_t hash = 0;
    bool of_pending = false;     ///< rows of the pending table (else of the active one)
    uint32_t deadline_tick = 0;
    uint16_t cursor = 0;         ///< next module to send rows to (round robin)
  };
  /// A scheduled switch whose copies are still going out.
  struct SwitchBurst {
    bool used = false;
    proto::SwitchOp op = proto::SwitchOp::commit;
    proto::NetMode mode = proto::NetMode::centralized;
    uint32_t hash = 0;
    uint64_t at_us = 0;          ///< the instant (commit)
    bool apply_pending = false;  ///< our own pending table is swapped in at the instant
    bool fired = false;          ///< the instant has passed and our own side of it is done
    uint8_t remaining = 0;
    uint64_t next_us = 0;
  };

  /// What the law reads and writes per node, and what telemetry reports.
  struct NodeState {
    uint16_t angle[kMaxNodes] = {};
    uint16_t cmp[kMaxNodes] = {};
    uint8_t flags[kMaxNodes] = {};
    uint8_t hold_base[kMaxNodes] = {};
    uint8_t in_order[kMaxNodes] = {};
    uint8_t known[kMaxNodes] = {};  ///< the node's angle takes part in the law
  };

  /// The tick schedule.
  struct TickClock {
    uint32_t period_us = proto::kTickDefaultUs;
    uint32_t index = 0;
    uint64_t next_us = 0;
  };

  /// A control frame that is repeated from poll().
  struct Burst {
    bool used = false;
    proto::RadioOp op = proto::RadioOp::arm;
    uint8_t target = 0;
    uint16_t base_left = 0;
    uint16_t base_right = 0;
    uint8_t remaining = 0;       ///< frames still to send (estop: until until_us)
    uint64_t next_us = 0;
    uint64_t until_us = 0;
  };
  static constexpr size_t kMaxBursts = 8;

  struct RequestServer;  // serial requests (coordinator_serial.cpp)

  // serial side (coordinator_serial.cpp)
  void serve_host();
  void send_telemetry();
  void send_learner_event(const proto::LearnerEvent& ev);
  void send_log(proto::LogLevel level, const char* text);
  RequestResult run_control(proto::RunOp op);
  RequestResult module_control(uint8_t module, proto::ModuleOp op);
  RequestResult provision(const Identity& id);
  RequestResult set_rearm_policy(uint32_t max_failsafe_ms);
  RadioTrust radio_trust() const;
  /// The host's set_tick; the next table may bring its own period.
  void set_tick_period(uint32_t period_us) { ticks_.period_us = period_us; }

  // radio side (coordinator_radio.cpp)
  void drain_radio();
  void on_radio_frame(size_t len);
  void on_report(const proto::RadioHeader& h, const proto::RadioReport& r);
  template <class M>
  Status send_radio(const M& m);
  void bump_epoch();
  void start_burst(proto::RadioOp op, uint8_t target, uint16_t base_left, uint16_t base_right);
  void run_bursts(uint64_t now_us);
  void send_control(proto::RadioOp op, uint8_t target, uint16_t base_left, uint16_t base_right);
  void track_modules();
  void send_commands();

  // gateway side (coordinator_gateway.cpp)
  RequestResult distribute();
  void on_phase(const proto::RadioHeader& h, const proto::RadioPhase& p);
  /// Effects of a run event on distributed mode: a push started, a switch
  /// back to centralized, an abort.
  void gateway_after_event(RunState from, RunEvent e);
  void gateway_tick(uint64_t now_us);
  void start_push(const TableBlob& blob, bool of_pending);
  void send_rows_round();
  void start_switch(proto::SwitchOp op, proto::NetMode mode, uint32_t hash, uint64_t at_us, bool apply_pending);
  void run_switch(uint64_t now_us);
  void relay_phases(uint64_t now_us);
  uint32_t stale_us() const;

  void enter_estop();
  /// The learned links' weight or candidates changed: they bound the integer
  /// law's scale, so its weights are quantized again.
  void on_learner_changed() { law_.prepare(table_, learner_); }

  CoordinatorConfig cfg_;
  Clock& clock_;
  Radio& radio_;
  SerialLink& serial_;
  Store& store_;
  SimHooks* sim_;

  StatCounters stats_;
  CoordinatorSession session_;
  SerialEndpoint host_;
  RunState run_ = RunState::stopped;
  /// RAM only: after a reboot the coordinator waits for the host again.
  uint32_t rearm_max_failsafe_ms_ = 0;
  TickClock ticks_;
  TableStage tables_;
  GraphTable table_;
  NodeState nodes_;
  ModuleTrack track_[kMaxModules];
  Burst burst_[kMaxBursts];
  Learner learner_;
  LawEngine law_;
  ExtraEdge extra_[2 * kMaxCandidates] = {};
  OrderParams order_;
  Calibration calib_;
  uint8_t radio_buf_[proto::kMaxRadio] = {};
  proto::Telemetry telemetry_;  // member, not stack: it is ~700 bytes
  // gateway
  Push push_;
  SwitchBurst switch_;
  NeighbourTable peers_;
  ModuleRows rows_scratch_;     // member, not stack: 1.3 KiB
  uint64_t out_of_date_ = 0;
  proto::NetMode start_mode_ = proto::NetMode::centralized;
};

}  // namespace sg
