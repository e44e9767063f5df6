// The simulated radio: one coordinator and N modules on a shared channel.
//
// Frames from the coordinator are broadcast to every module; frames from a
// module go to the coordinator only (on ESP-NOW they would be unicast to its
// MAC, and modules ignore each other's reports anyway; not copying them to 63
// other modules is what keeps 64-module runs fast). Each directed link
// (coordinator->module m, module m->coordinator) has its own random stream
// and its own loss state, so the links are independent and reproducible.
//
// Per frame: latency + uniform jitter, loss (independent, or Gilbert-Elliott
// bursts when burst_len exceeds what independent loss would give),
// duplication, reordering (the frame is held back and delivered just after
// the next frame on its link, or after 200 ms if none follows), and a per-
// module link cut. `ideal` delivers every frame instantly and losslessly.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "sg/hal.hpp"
#include "sg/sim/rng.hpp"

namespace sg::sim {

struct RadioParams {
  bool ideal = false;
  double loss = 0.01;          ///< mean frame loss probability
  double burst_len = 1.0;      ///< mean loss burst length in frames (1 = independent)
  uint32_t latency_us = 3000;  ///< mean one-way latency
  uint32_t jitter_us = 1000;   ///< latency spread, uniform +-
  double duplicate = 0.0;      ///< probability a frame arrives twice
  double reorder = 0.0;        ///< probability a frame is overtaken by the next one
  size_t inbox_frames = 64;    ///< receive queue per endpoint; overflow is dropped
};

struct RadioStats {
  uint64_t sent = 0;        ///< send() calls accepted
  uint64_t delivered = 0;   ///< frames put into an inbox
  uint64_t lost = 0;        ///< dropped by the loss model
  uint64_t cut = 0;         ///< dropped because a link was cut
  uint64_t duplicated = 0;  ///< extra copies scheduled
  uint64_t reordered = 0;   ///< frames held back
  uint64_t overflow = 0;    ///< dropped because an inbox was full
  uint64_t oversize = 0;    ///< send() refused: longer than MAX_RADIO
};

class RadioChannel;

/// One node's sg::Radio on the channel.
class SimRadio final : public Radio {
 public:
  SimRadio(RadioChannel* channel, uint32_t endpoint) : channel_(channel), endpoint_(endpoint) {}
  [[nodiscard]] Status send(const uint8_t* frame, size_t len) override;
  [[nodiscard]] Status receive(uint8_t* buf, size_t cap, size_t* len) override;

 private:
  RadioChannel* channel_;
  uint32_t endpoint_;
};

class RadioChannel {
 public:
  static constexpr size_t kMaxFrame = 250;  // MAX_RADIO in the schema

  /// `now_us` points at the world clock (frames are stamped with world time).
  RadioChannel(size_t modules, const RadioParams& params, uint64_t seed, const uint64_t* now_us);

  Radio& coordinator() { return *radios_[0]; }
  Radio& module(size_t m) { return *radios_[m + 1]; }
  size_t modules() const { return radios_.size() - 1; }

  void set_params(const RadioParams& p);
  const RadioParams& params() const { return params_; }
  void set_cut(size_t module, bool cut);
  bool cut(size_t module) const { return cut_[module]; }
  /// The coordinator hears and sends nothing (a stalled coordinator).
  void set_coordinator_cut(bool cut) { coordinator_cut_ = cut; }
  /// Drops everything queued for an endpoint (its RAM is gone after a reboot).
  void clear_inbox_of_module(size_t module);
  void clear_inbox_of_coordinator();

  /// Moves every frame due at or before now into its inbox.
  void deliver_due();
  /// World time of the next scheduled delivery, UINT64_MAX if none.
  uint64_t next_due_us() const;
  const RadioStats& stats() const { return stats_; }

 private:
  friend class SimRadio;
  struct Frame {
    uint16_t len = 0;
    uint32_t refs = 0;  // deliveries and inbox entries still pointing here
    uint8_t data[kMaxFrame];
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

  Status transmit(uint32_t src, const uint8_t* frame, size_t len);
  Status take(uint32_t endpoint, uint8_t* buf, size_t cap, size_t* len);
  void send_on_link(uint32_t link, uint32_t dst, uint32_t frame);
  uint32_t store_frame(const uint8_t* data, size_t len);
  void unref(uint32_t frame);
  bool lose(Link& l);
  bool endpoint_cut(uint32_t endpoint) const { return endpoint == 0 ? coordinator_cut_ : cut_[endpoint - 1]; }
  void push_inbox(uint32_t dst, uint32_t frame);
  void schedule(Delivery d);

  RadioParams params_;
  const uint64_t* now_us_;
  std::vector<std::unique_ptr<SimRadio>> radios_;
  std::vector<std::deque<uint32_t>> inbox_;
  std::vector<Frame> pool_;
  std::vector<uint32_t> free_;
  size_t held_count_ = 0;
  std::vector<Link> links_;  // 2*m: coordinator -> module m, 2*m+1: module m -> coordinator
  std::vector<bool> cut_;
  bool coordinator_cut_ = false;
  std::vector<Delivery> heap_;
  uint64_t order_ = 0;
  RadioStats stats_;
};

}  // namespace sg::sim
