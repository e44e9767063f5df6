// The simulated radio: one coordinator and N modules on a shared channel.
// It is the one lossy-channel model of the project: the emulator, the core
// tests and the reliability checks all run the firmware on it.
//
// Frames from the coordinator are broadcast to every module; frames from a
// module go to the coordinator only (modules ignore each other's reports;
// not copying them to 63 other modules is what keeps 64-module runs fast),
// unless module_broadcast is chosen at construction: then a module's frame
// also reaches every other module, as an ESP-NOW broadcast does (a
// coordinator-free collective needs it). Each directed link
// (coordinator->module m, module m->coordinator, and with module_broadcast
// the peers->module m link of each receiver) has its own random stream and
// its own loss state, so the links are independent and reproducible.
//
// Per frame: latency + uniform jitter, loss (independent, or Gilbert-Elliott
// bursts when burst_len exceeds what independent loss would give),
// duplication, reordering (the frame is held back and delivered just after
// the next frame on its link, or after hold_timeout_us if none follows), and
// link cuts per module and direction. `ideal` delivers every frame instantly
// and losslessly. Each direction can have its own parameters.
//
// With the airtime model on (AirParams, see air_medium.hpp) a frame first
// waits for the shared medium: it is queued at its sender, contends, and is
// on air for its airtime at the PHY rate; frames that overlap are lost at
// every receiver. What leaves the air intact then goes through the per-link
// model above from the moment its transmission ended (latency then stands
// for the receiving stack, loss for fading). Off (the default), nothing of
// it runs and the channel draws exactly the numbers it always drew.
//
// Test hooks (the emulator's faults use the same ones): silencing an endpoint
// (a powered-off device sends and hears nothing), a filter that drops chosen
// frames on delivery, injecting a frame straight into an inbox (replays,
// forgeries) and an observer that sees every frame sent and taken.
//
// Every queue has a fixed capacity chosen at construction, so the channel
// never allocates while the firmware calls into it; what does not fit is
// dropped and counted, as a full receive queue drops on hardware.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "sg/hal.hpp"
#include "sg/sim/air_medium.hpp"
#include "sg/sim/rng.hpp"

namespace sg::sim {

/// down: coordinator -> modules, up: modules -> coordinator.
enum class Direction : uint8_t { down = 0, up = 1 };

struct RadioParams {
  bool ideal = false;
  double loss = 0.01;          ///< mean frame loss probability
  double burst_len = 1.0;      ///< mean loss burst length in frames (1 = independent)
  uint32_t latency_us = 3000;  ///< mean one-way latency
  uint32_t jitter_us = 1000;   ///< latency spread, uniform +-
  double duplicate = 0.0;      ///< probability a frame arrives twice
  double reorder = 0.0;        ///< probability a frame is overtaken by the next one
  uint32_t hold_timeout_us = 200000;  ///< a held frame with no successor is delivered after this
  size_t inbox_frames = 64;    ///< receive queue per endpoint; overflow is dropped
  bool module_broadcast = false;  ///< module frames reach every module too (taken at construction only)
};

struct RadioStats {
  uint64_t sent = 0;        ///< send() calls accepted
  uint64_t delivered = 0;   ///< frames put into an inbox
  uint64_t lost = 0;        ///< dropped by the loss model
  uint64_t cut = 0;         ///< dropped because a link was cut
  uint64_t duplicated = 0;  ///< extra copies scheduled
  uint64_t reordered = 0;   ///< frames held back
  uint64_t overflow = 0;    ///< dropped because an inbox or the in-flight queue was full
  uint64_t oversize = 0;    ///< send() refused: longer than MAX_RADIO
  uint64_t filtered = 0;    ///< dropped by the test filter
  uint64_t silenced = 0;    ///< sends from or deliveries to a silenced endpoint
  uint64_t refused = 0;     ///< send() refused: the sender's transmit queue was full (airtime model)
  uint64_t collided = 0;    ///< frames lost on air in an overlap (airtime model), once per frame
};

/// One frame as it travels (MAX_RADIO in the schema is 250 bytes).
struct RadioFrame {
  static constexpr size_t kMax = 250;
  uint16_t len = 0;
  uint8_t data[kMax];
};

/// Sees every frame an endpoint sends and every frame it takes (just before
/// the device gets it). Endpoint 0 is the coordinator, 1 + m module m.
class RadioObserver {
 public:
  virtual ~RadioObserver() = default;
  virtual void on_send(uint32_t /*endpoint*/, const uint8_t* /*frame*/, size_t /*len*/) {}
  virtual void on_take(uint32_t /*endpoint*/, const RadioFrame& /*frame*/) {}
};

class RadioChannel;

/// One node's sg::Radio on the channel.
class SimRadio final : public Radio {
 public:
  SimRadio(RadioChannel* channel, uint32_t endpoint) : channel_(channel), endpoint_(endpoint) {}
  [[nodiscard]] Status send(const uint8_t* frame, size_t len) override;
  [[nodiscard]] Status receive(uint8_t* buf, size_t cap, size_t* len) override;
  /// A full inbox drops frames as a full receive ring does on hardware.
  RadioDriverStats driver_stats() const override;

 private:
  RadioChannel* channel_;
  uint32_t endpoint_;
};

class RadioChannel final : private AirSink {
 public:
  static constexpr size_t kMaxFrame = RadioFrame::kMax;
  /// Deliveries that may be scheduled at once, per directed link.
  static constexpr size_t kInFlightPerLink = 128;

  /// `now_us` points at the world clock (frames are stamped with world time).
  /// The inbox capacity is params.inbox_frames; a later set_params cannot grow it.
  RadioChannel(size_t modules, const RadioParams& params, uint64_t seed, const uint64_t* now_us);
  /// The same with the airtime model as `air` says (air.enabled false: as above).
  RadioChannel(size_t modules, const RadioParams& params, const AirParams& air, uint64_t seed,
               const uint64_t* now_us);
  ~RadioChannel() override;

  Radio& coordinator() { return *radios_[0]; }
  Radio& module(size_t m) { return *radios_[m + 1]; }
  size_t modules() const { return radios_.size() - 1; }

  /// Both directions.
  void set_params(const RadioParams& p);
  void set_params(Direction d, const RadioParams& p);
  /// The downlink's parameters (the same as the uplink's unless set apart).
  const RadioParams& params() const { return params_[0]; }
  const RadioParams& params(Direction d) const { return params_[static_cast<size_t>(d)]; }

  /// Cuts module m's link both ways.
  void set_cut(size_t module, bool cut);
  void set_cut(size_t module, Direction d, bool cut);
  bool cut(size_t module) const { return cut_down_[module] || cut_up_[module]; }
  /// Distributed mode chosen at run time: the peers links (there only when
  /// module_broadcast was chosen at construction) start or stop carrying
  /// frames. False, and nothing changes, without them.
  bool set_peers_on(bool on) {
    peers_on_ = on && module_broadcast_;
    return module_broadcast_;
  }
  bool peers_on() const { return module_broadcast_ && peers_on_; }
  /// The coordinator hears and sends nothing (a stalled coordinator).
  void set_coordinator_cut(bool cut) { coordinator_cut_ = cut; }
  /// A silenced endpoint (0 coordinator, 1 + m module m) is powered off: what
  /// it sends goes nowhere and nothing reaches its inbox.
  void set_silent(uint32_t endpoint, bool silent);
  bool silent(uint32_t endpoint) const { return silent_[endpoint]; }
  /// Drops everything queued for an endpoint (its RAM is gone after a reboot).
  void clear_inbox_of_module(size_t module) { clear_inbox(static_cast<uint32_t>(module + 1)); }
  void clear_inbox_of_coordinator() { clear_inbox(0); }
  void clear_inbox(uint32_t endpoint);
  size_t inbox_size(uint32_t endpoint) const { return inbox_[endpoint].count; }
  /// Frames dropped because this endpoint's inbox was full.
  uint32_t inbox_overflow(uint32_t endpoint) const { return inbox_overflow_[endpoint]; }

  /// Test hook: frames on their way to `dst` are dropped when this returns true.
  std::function<bool(uint32_t dst, const RadioFrame& f)> filter;
  /// Test hook: told of every frame sent and taken (nullptr: nobody).
  RadioObserver* observer = nullptr;
  /// Test hook: puts a frame straight into an endpoint's inbox, past the loss
  /// model and the filter (a replay or a forgery from a third party).
  void inject(uint32_t dst, const uint8_t* frame, size_t len);

  /// Moves every frame due at or before now into its inbox.
  void deliver_due();
  /// World time of the next scheduled delivery, UINT64_MAX if none.
  uint64_t next_due_us() const;
  const RadioStats& stats() const { return stats_; }
  /// The airtime model, nullptr when it is off.
  const AirMedium* air() const { return air_.get(); }
  /// What endpoint's driver reports (its inbox overflow, and with the
  /// airtime model its airtime, collisions, deferrals, waits and the
  /// medium's busy fraction).
  RadioDriverStats driver_stats(uint32_t endpoint) const;

 private:
  friend class SimRadio;
  struct Slot {
    RadioFrame frame;
    uint32_t refs = 0;  // deliveries and inbox entries still pointing here
  };
  // Frames live once in a pool (a broadcast to 64 modules is one copy); the
  // delivery heap and the inboxes hold pool indices.
  struct Delivery {
    uint64_t due_us;
    uint64_t order;  // tie-break: equal due times keep send order (determinism)
    uint32_t dst;    // endpoint
    uint32_t frame;  // pool index
  };
  struct Link {
    Rng rng;
    bool bad = false;  // Gilbert-Elliott state
    bool has_held = false;
    uint64_t held_since_us = 0;
    Delivery held{};
  };
  struct Later {
    bool operator()(const Delivery& a, const Delivery& b) const {
      return a.due_us != b.due_us ? a.due_us > b.due_us : a.order > b.order;
    }
  };
  // A fixed ring of pool indices.
  struct Inbox {
    std::vector<uint32_t> ring;
    size_t head = 0;
    size_t count = 0;
  };

  Status transmit(uint32_t src, const uint8_t* frame, size_t len);
  Status take(uint32_t endpoint, uint8_t* buf, size_t cap, size_t* len);
  void fan_out(uint32_t src, uint32_t frame, uint64_t at_us);
  void send_on_link(uint32_t link, uint32_t dst, uint32_t frame, uint64_t at_us);
  void on_air_end(uint32_t src, uint32_t frame, uint64_t end_us, bool collided) override;
  void on_air_dropped(uint32_t frame) override { unref(frame); }
  bool store_frame(const uint8_t* data, size_t len, uint32_t* index);
  void unref(uint32_t frame);
  bool lose(Link& l, const RadioParams& p);
  // Links 2m and 2m+1: coordinator -> module m and back; 2N + m: peers -> module m (a module receiving).
  Direction direction_of_link(uint32_t link) const {
    return link >= 2 * cut_down_.size() || link % 2 == 0 ? Direction::down : Direction::up;
  }
  size_t module_of_link(uint32_t link) const {
    return link >= 2 * cut_down_.size() ? link - 2 * cut_down_.size() : link / 2;
  }
  bool delivery_cut(uint32_t dst) const { return dst == 0 ? coordinator_cut_ : cut_down_[dst - 1]; }
  void push_inbox(uint32_t dst, uint32_t frame, bool filtered_path);
  bool schedule(Delivery d);
  uint32_t hold_timeout_of(uint32_t link) const {
    return params_[static_cast<size_t>(direction_of_link(link))].hold_timeout_us;
  }

  RadioParams params_[2];
  const uint64_t* now_us_;
  std::vector<std::unique_ptr<SimRadio>> radios_;
  std::vector<Inbox> inbox_;
  std::vector<uint32_t> inbox_overflow_;  // per endpoint, for its driver stats
  std::vector<Slot> pool_;
  std::vector<uint32_t> free_;
  size_t held_count_ = 0;
  uint64_t held_release_us_ = UINT64_MAX;  // no held frame is due before this (may be early, never late)
  std::vector<Link> links_;  // 2*m: coordinator -> module m, 2*m+1: module m -> coordinator, 2*N+m: peers -> module m
  bool module_broadcast_ = false;
  bool peers_on_ = true;  // with module_broadcast: the peers links carry frames (set_peers_on)
  std::vector<bool> cut_down_, cut_up_, silent_;
  bool coordinator_cut_ = false;
  std::vector<Delivery> heap_;
  size_t heap_capacity_ = 0;
  uint64_t order_ = 0;
  RadioStats stats_;
  std::unique_ptr<AirMedium> air_;
};

}  // namespace sg::sim
