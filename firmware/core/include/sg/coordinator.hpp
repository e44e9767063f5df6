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
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/graph_table.hpp"
#include "sg/hal.hpp"
#include "sg/identity.hpp"
#include "sg/law.hpp"
#include "sg/learner.hpp"
#include "sg/order.hpp"
#include "sg/proto/messages.hpp"
#include "sg/proto/status.hpp"
#include "sg/radio_frame.hpp"
#include "sg/serial_frame.hpp"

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
  uint64_t next_tick_us() const { return next_tick_us_; }
  /// One control tick (see file comment). Safe to call at any time.
  void tick();
  /// Sends an ack with this seq (used by the world after sim_step).
  [[nodiscard]] Status send_ack(uint16_t seq);
  /// Sends a nack (used by the world if a sim_step cannot finish).
  [[nodiscard]] Status send_nack(uint16_t seq, Status status, uint16_t detail, const char* reason);

  // ---- read-only state for the emulator, the ESP32 glue and tests
  bool provisioned() const { return provisioned_; }
  bool running() const { return running_; }
  bool estopped() const { return estop_; }
  bool fingerprint_locked() const { return fingerprint_locked_; }
  bool table_pending() const { return staging_ == Staging::pending; }
  uint8_t state_flags() const;
  uint32_t tick_index() const { return tick_index_; }
  uint32_t tick_period_us() const { return tick_period_us_; }
  uint32_t table_hash() const { return table_.hash(); }
  uint8_t module_count() const { return table_.modules(); }
  uint16_t node_count() const { return table_.nodes(); }
  const GraphTable& table() const { return table_; }
  /// Comparator sent for the node in the last tick (0 outside the table).
  uint16_t comparator(size_t node) const { return node < kMaxNodes ? cmp_[node] : 0; }
  /// Latest angle of the node, ANGLE_COUNTS units.
  uint16_t angle_counts(size_t node) const { return node < kMaxNodes ? angle_[node] : 0; }
  /// proto::NodeFlag bits of the node as of the last tick.
  uint8_t node_flags(size_t node) const { return node < kMaxNodes ? node_flags_[node] : 0; }
  bool module_deactivated(size_t m) const { return m < kMaxModules && track_[m].deactivated; }
  /// proto::ModuleStatusFlag bits of the module's latest report.
  uint8_t module_status(size_t m) const { return m < kMaxModules ? track_[m].status : 0; }
  uint32_t stat(proto::Stat s) const;
  uint32_t epoch() const { return epoch_; }
  /// False once an epoch could not be persisted: the radio stays silent (an
  /// unpersisted epoch could repeat after a reboot) until the next begin().
  bool epoch_persisted() const { return epoch_ok_; }
  /// False when the module epoch record was corrupt at boot: radio off until provisioned again.
  bool replay_floors_known() const { return floors_ok_; }
  /// Highest radio epoch accepted from module m and persisted (0: never heard).
  uint32_t module_epoch_floor(size_t m) const { return m < kMaxModules ? module_epoch_[m] : 0; }
  const OrderParams& order() const { return order_; }
  const Learner& learner() const { return learner_; }

 private:
  enum class Staging : uint8_t { idle, receiving, pending };

  struct ModuleTrack {
    bool heard = false;          ///< a report arrived since boot
    bool fresh = false;          ///< a report arrived since the last tick
    bool deactivated = false;
    bool reactivating = false;   ///< reactivate sent, no report seen yet
    uint8_t status = 0;
    uint32_t last_report_tick = 0;
    uint32_t epoch_seen = 0;     ///< the module's radio epoch last accepted
    uint32_t deaf_ticks = 0;     ///< consecutive ticks its reports show it does not hear us
    uint32_t bumped_for_epoch = 0;
    uint16_t report_tick_lag = 0;
    uint32_t last_heard_tick = 0; ///< our tick echoed in its latest report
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

  struct Handler;  // serial request dispatch target (coordinator_serial.cpp)
  friend struct Handler;

  // serial side (coordinator_serial.cpp)
  void handle_frame(uint8_t msg_id, uint16_t seq, const uint8_t* payload, size_t len);
  template <class M>
  Status reply(const M& m, uint16_t seq);
  void send_telemetry();
  void send_learner_event(const proto::LearnerEvent& ev);

  // tables (coordinator_table.cpp)
  Status stage_commit(uint32_t hash);
  void apply_pending_table();
  const TableBlob* active_blob() const;
  TableBlob& staging_blob();

  // radio side (coordinator_radio.cpp)
  void drain_radio();
  void on_report(const proto::RadioHeader& h, const proto::RadioReport& r);
  template <class M>
  Status send_radio(const M& m);
  void next_counter();
  void bump_epoch();
  void start_burst(proto::RadioOp op, uint8_t target, uint16_t base_left, uint16_t base_right);
  void run_bursts(uint64_t now_us);
  void send_control(proto::RadioOp op, uint8_t target, uint16_t base_left, uint16_t base_right);
  void track_modules();
  void send_commands();

  void enter_estop();
  void count(proto::Stat s, uint32_t n = 1);
  void send_log(proto::LogLevel level, const char* text);
  Status write_frame(size_t len);
  Status load_module_epochs();
  Status raise_module_epoch(uint8_t module, uint32_t epoch);
  Status clear_module_epochs();
  bool same_network(const Identity& id) const;

  CoordinatorConfig cfg_;
  Clock& clock_;
  Radio& radio_;
  SerialLink& serial_;
  Store& store_;
  SimHooks* sim_;

  Identity identity_;
  bool provisioned_ = false;
  bool fingerprint_locked_ = false;
  uint32_t epoch_ = 0;
  uint32_t counter_ = 0;
  bool epoch_ok_ = true;
  bool floors_ok_ = true;
  uint32_t module_epoch_[kMaxModules] = {};  ///< persisted replay floors (StoreKey::module_epochs)

  // serial
  SerialDecoder decoder_;
  uint8_t body_[proto::kMaxBody] = {};
  uint8_t frame_[kMaxSerialFrame + 1] = {};  // [0] is the flush delimiter written before every frame
  uint16_t event_seq_ = 0;
  uint16_t nack_detail_ = kNoDetail;
  const char* nack_reason_ = "";

  // tables: blob_[active_] is the running table's blob, the other one stages
  TableBlob blob_[2];
  uint8_t active_ = 0;
  bool has_table_ = false;
  Staging staging_ = Staging::idle;
  uint32_t expect_len_ = 0;
  uint32_t expect_hash_ = 0;
  EdgeSeen seen_;
  GraphTable table_;

  // run state
  bool running_ = false;
  bool estop_ = false;
  uint32_t tick_period_us_ = proto::kTickDefaultUs;
  uint32_t tick_index_ = 0;
  uint64_t next_tick_us_ = 0;
  uint64_t estop_since_us_ = 0;

  // per node / module
  uint16_t angle_[kMaxNodes] = {};
  uint16_t cmp_[kMaxNodes] = {};
  uint8_t node_flags_[kMaxNodes] = {};
  uint8_t hold_base_[kMaxNodes] = {};
  uint8_t in_order_[kMaxNodes] = {};
  PhaseVectors phase_ = {};
  ModuleTrack track_[kMaxModules];
  ReplayGuard guard_[kMaxModules];
  Burst burst_[kMaxBursts];

  Learner learner_;
  ExtraEdge extra_[2 * kMaxCandidates] = {};
  OrderParams order_;
  uint32_t stats_[kStatCount] = {};
  uint8_t radio_buf_[proto::kMaxRadio] = {};
  proto::Telemetry telemetry_;  // member, not stack: it is ~700 bytes

  // calibration curves, one packed entry per node (the Store record's layout)
  static constexpr size_t kCalibEntryBytes = 17;  // valid u8, c0 c1 c2 f32, cmp_min cmp_max u16
  uint8_t calib_[1 + kMaxNodes * kCalibEntryBytes] = {};
  static_assert(sizeof(uint8_t[1 + kMaxNodes * kCalibEntryBytes]) <= kMaxStoreRecordBytes,
                "calibration record must fit every Store");
};

}  // namespace sg
