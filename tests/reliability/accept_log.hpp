// Tells, for every radio frame a device took from the channel, whether the
// device accepted it: the device's radio_rx counter is compared just before
// it takes its next frame (a device handles one frame completely before it
// asks for the next) and after every step.
#pragma once

#include <set>
#include <vector>

#include "rel_rig.hpp"

namespace rel {

struct Taken {
  size_t endpoint;
  proto::RadioHeader h;
  bool accepted;
  bool injected;  ///< put there by the test (a replay), not sent by a device
  Bytes frame;
};

class AcceptLog final : public sg::sim::RadioObserver {
 public:
  explicit AcceptLog(Rig& r) : r_(r), pending_(r.modules() + 1) {}

  void on_take(uint32_t ep, const RadioFrame& f) override {
    close(ep);
    Pending& p = pending_[ep];
    p.has = true;
    p.before = rx(ep);
    p.frame.assign(f.data, f.data + f.len);
  }
  /// Call after every step (Rig::on_step) and before reading `log`.
  void close_all() {
    for (size_t ep = 0; ep < pending_.size(); ++ep) close(ep);
  }
  /// Frames the test injected are recognised by their bytes.
  void mark_injected(const Bytes& f) { injected_.insert(f); }

  std::vector<Taken> log;
  bool keep_frames = false;

 private:
  struct Pending {
    bool has = false;
    uint32_t before = 0;
    Bytes frame;
  };
  uint32_t rx(size_t ep) const {
    return ep == 0 ? r_.coord().stat(proto::Stat::radio_rx) : r_.module(ep - 1).stat(proto::Stat::radio_rx);
  }
  void close(size_t ep) {
    Pending& p = pending_[ep];
    if (!p.has) return;
    p.has = false;
    Taken t;
    t.endpoint = ep;
    t.h = peek_header(p.frame.data(), p.frame.size());
    t.accepted = rx(ep) > p.before;
    t.injected = injected_.count(p.frame) != 0;
    if (keep_frames || t.accepted) t.frame = p.frame;
    log.push_back(std::move(t));
  }
  Rig& r_;
  std::vector<Pending> pending_;
  std::set<Bytes> injected_;
};

}  // namespace rel
