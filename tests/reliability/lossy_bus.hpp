// A seeded lossy radio medium for core-level reliability tests.
//
// Endpoint 0 is the coordinator, endpoint 1 + m is module m. Coordinator
// frames are broadcast to every module, module frames go to the coordinator
// (as in the emulator). Each directed link has its own random stream and its
// own loss state: independent loss, or Gilbert-Elliott bursts (mean burst
// length), duplication, reordering (a frame is held back and delivered right
// after the next frame on its link, or after hold_steps calls of step()),
// per-direction link cuts and a user filter. Queues are fixed rings, so the
// medium never allocates while the core calls into it (check 8 counts heap
// allocations made inside core calls).
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <vector>

#include "rel_campaign.hpp"
#include "sg/hal.hpp"

namespace rel {

struct ChannelParams {
  double loss = 0.0;       ///< mean loss probability
  double burst_len = 1.0;  ///< mean loss burst in frames; above 1/(1-loss) uses Gilbert-Elliott
  double duplicate = 0.0;  ///< probability a frame is delivered twice
  double reorder = 0.0;    ///< probability a frame is overtaken by the next one
  uint32_t hold_steps = 200;
};

struct BusFrame {
  uint16_t len = 0;
  uint8_t data[250];
};

/// Called for every frame an endpoint hands to its device, just before it does.
class BusObserver {
 public:
  virtual ~BusObserver() = default;
  virtual void on_take(size_t endpoint, const BusFrame& f) = 0;
};

class LossyBus;

class BusRadio final : public sg::Radio {
 public:
  BusRadio(LossyBus* bus, size_t ep) : bus_(bus), ep_(ep) {}
  [[nodiscard]] sg::Status send(const uint8_t* frame, size_t len) override;
  [[nodiscard]] sg::Status receive(uint8_t* buf, size_t cap, size_t* len) override;

 private:
  LossyBus* bus_;
  size_t ep_;
};

class LossyBus {
 public:
  static constexpr size_t kInbox = 128;

  LossyBus(size_t modules, uint64_t seed) : n_(modules), ends_(modules + 1), links_(2 * modules) {
    for (size_t e = 0; e <= modules; ++e) ends_[e].radio = std::make_unique<BusRadio>(this, e);
    for (size_t l = 0; l < links_.size(); ++l) links_[l].rng = Rng(seed * 1000003ull + l);
    cut_down.assign(modules, false);
    cut_up.assign(modules, false);
    dead.assign(modules + 1, false);
  }

  sg::Radio& coordinator() { return *ends_[0].radio; }
  sg::Radio& module(size_t m) { return *ends_[m + 1].radio; }

  ChannelParams down;  ///< coordinator -> modules
  ChannelParams up;    ///< modules -> coordinator
  std::vector<bool> cut_down, cut_up;
  std::vector<bool> dead;  ///< endpoint powered off: sends nothing, its inbox is dropped
  /// Drop a frame on its way to endpoint dst when this returns true.
  std::function<bool(size_t dst, const BusFrame&)> filter;
  BusObserver* observer = nullptr;

  // counters of the medium
  uint64_t sent = 0, delivered = 0, lost = 0, duplicated = 0, reordered = 0, overflow = 0, filtered = 0;

  /// Puts a frame straight into an endpoint's inbox (replays, forgeries).
  void inject(size_t dst, const uint8_t* f, size_t len) {
    BusFrame b;
    b.len = static_cast<uint16_t>(len);
    std::memcpy(b.data, f, len);
    push(dst, b, false);
  }
  void clear_inbox(size_t ep) { ends_[ep].head = ends_[ep].count = 0; }
  size_t inbox_size(size_t ep) const { return ends_[ep].count; }

  /// Releases frames held for reordering that waited too long.
  void step() {
    for (Link& l : links_) {
      if (l.has_held && ++l.held_steps >= (l.up ? up.hold_steps : down.hold_steps)) {
        l.has_held = false;
        push(l.dst, l.held);
      }
    }
  }

 private:
  friend class BusRadio;
  struct End {
    std::unique_ptr<BusRadio> radio;
    std::array<BusFrame, kInbox> q;
    size_t head = 0, count = 0;
  };
  struct Link {
    Rng rng{1};
    bool bad = false;
    bool has_held = false;
    bool up = false;
    size_t dst = 0;
    uint32_t held_steps = 0;
    BusFrame held;
  };

  bool lose(Link& l, const ChannelParams& p) {
    if (p.loss <= 0) return false;
    if (p.loss >= 1) return true;
    if (p.burst_len <= 1.0 / (1.0 - p.loss)) return l.rng.chance(p.loss);
    const double b2g = 1.0 / p.burst_len;
    const double g2b = p.loss * b2g / (1.0 - p.loss);  // stationary P(bad) = loss
    l.bad = l.bad ? !l.rng.chance(b2g) : l.rng.chance(g2b);
    return l.bad;
  }

  void push(size_t dst, const BusFrame& f, bool filtered_path = true) {
    if (dead[dst]) return;
    if (filtered_path && filter && filter(dst, f)) {
      ++filtered;
      return;
    }
    End& e = ends_[dst];
    if (e.count == kInbox) {
      ++overflow;
      return;
    }
    e.q[(e.head + e.count) % kInbox] = f;
    ++e.count;
    ++delivered;
  }

  void on_link(size_t link, size_t dst, bool is_up, const BusFrame& f) {
    Link& l = links_[link];
    l.up = is_up;
    l.dst = dst;
    const ChannelParams& p = is_up ? up : down;
    const bool lost_now = lose(l, p);
    const bool dup = l.rng.chance(p.duplicate);
    const bool hold = l.rng.chance(p.reorder);
    if (lost_now) {
      ++lost;
      return;
    }
    const bool had_held = l.has_held;
    BusFrame held_copy;
    if (had_held) {
      held_copy = l.held;
      l.has_held = false;
    }
    if (hold && !had_held) {
      ++reordered;
      l.has_held = true;
      l.held_steps = 0;
      l.held = f;
    } else {
      push(dst, f);
    }
    if (had_held) push(dst, held_copy);  // overtaken by this frame
    if (dup) {
      ++duplicated;
      push(dst, f);
    }
  }

  sg::Status send_from(size_t ep, const uint8_t* frame, size_t len) {
    if (len == 0 || len > 250) return sg::Status::bad_length;
    if (dead[ep]) return sg::Status::ok;  // a powered-off device sends nothing
    ++sent;
    BusFrame f;
    f.len = static_cast<uint16_t>(len);
    std::memcpy(f.data, frame, len);
    if (ep == 0) {
      for (size_t m = 0; m < n_; ++m) {
        if (!cut_down[m]) on_link(2 * m, m + 1, false, f);
      }
    } else if (!cut_up[ep - 1]) {
      on_link(2 * (ep - 1) + 1, 0, true, f);
    }
    return sg::Status::ok;
  }

  sg::Status take(size_t ep, uint8_t* buf, size_t cap, size_t* len) {
    End& e = ends_[ep];
    if (e.count == 0) return sg::Status::not_found;
    const BusFrame& f = e.q[e.head];
    e.head = (e.head + 1) % kInbox;
    --e.count;
    if (observer != nullptr) observer->on_take(ep, f);
    if (f.len > cap) return sg::Status::buffer_too_small;
    std::memcpy(buf, f.data, f.len);
    *len = f.len;
    return sg::Status::ok;
  }

  size_t n_;
  std::vector<End> ends_;
  std::vector<Link> links_;
};

inline sg::Status BusRadio::send(const uint8_t* frame, size_t len) { return bus_->send_from(ep_, frame, len); }
inline sg::Status BusRadio::receive(uint8_t* buf, size_t cap, size_t* len) { return bus_->take(ep_, buf, cap, len); }

}  // namespace rel
