// One device's end of the radio link's security: who it is (identity), the
// epoch it sends in, the (epoch, counter) window and persisted floor of every
// peer it listens to, and the counting of every frame it refuses.
//
// The coordinator and the modules own one each. They differ in two facts that
// go together, so the role (a template parameter) says both: a coordinator
// sends as kCoordinatorId and tracks one floor per module slot
// (StoreKey::module_epochs); a module sends as its device id and tracks its
// coordinator's floor as peer 0 (StoreKey::peer_epoch) and every other
// module's as peer 1 + m (StoreKey::neighbour_epochs), which distributed mode
// needs: phase reports come from the other modules.
//
// Epoch rule (protocol SPEC, replay rule): every boot and every counter wrap
// starts a new epoch that is persisted before its first frame. A receiver
// that restarts refuses every epoch up to and including the highest one it
// persisted: it trusts only strictly newer sessions, so no frame recorded
// before its restart can ever be accepted again. The peer notices that it is
// not heard and starts a new epoch (see Coordinator and Module).
//
// Order of use for a received frame: open() (tag and header), check() (replay
// window), decode the body, then accept() (floor to flash, window moved).
// Anything refused on the way changes no state and is counted once.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/hal.hpp"
#include "sg/identity.hpp"
#include "sg/proto/messages.hpp"
#include "sg/proto/status.hpp"
#include "sg/radio_frame.hpp"
#include "sg/stat_counters.hpp"

namespace sg {

enum class SessionRole : uint8_t { coordinator, module };

/// What start_boot_epoch() found.
enum class BootEpoch : uint8_t {
  fresh,           ///< a new epoch, persisted: the radio may send
  record_corrupt,  ///< the stored epoch is unreadable: silent until provisioned with a new key
  not_saved,       ///< the new epoch could not be persisted: silent this boot
};

template <SessionRole R>
class RadioSession {
 public:
  /// Peers whose windows are kept: every module slot, or the coordinator.
  static constexpr size_t kPeers = R == SessionRole::coordinator ? kMaxModules : 1 + kMaxModules;

  RadioSession(Store& store, StatCounters& stats) : store_(store), stats_(stats) {}
  RadioSession(const RadioSession&) = delete;
  RadioSession& operator=(const RadioSession&) = delete;

  // ---- boot, in the owner's order (each step is reported by the owner)
  /// ok, not_found (never provisioned) or store_error (record corrupt).
  [[nodiscard]] Status load_identity();
  /// Loads every peer's floor; store_error if the record is corrupt (then
  /// nothing is heard until provisioned with a new key: any frame could be a
  /// recording).
  [[nodiscard]] Status load_floors();
  /// Starts this boot's epoch (stored + 1, persisted) with the counter at
  /// first_counter. A corrupt record is never replaced by a guess: a low
  /// guess would reuse old epochs, whose recordings would then verify.
  BootEpoch start_boot_epoch(uint32_t first_counter);

  // ---- sending
  /// Seals m with our (epoch, counter) and advances the counter; at the wrap
  /// a new epoch is started and persisted before it is used (if that fails,
  /// epoch_persisted() turns false and nothing is sent any more).
  /// not_provisioned / store_error when the radio must stay silent.
  template <class M>
  [[nodiscard]] Status seal(const M& m, uint8_t* out, size_t cap, size_t* len) {
    if (!provisioned_) return Status::not_provisioned;
    if (!sending()) return Status::store_error;
    proto::RadioHeader h;
    h.version = proto::kRadioVersion;
    h.network_id = identity_.network_id;
    h.sender = R == SessionRole::coordinator ? kCoordinatorId : identity_.device_id;
    h.epoch = epoch_;
    h.counter = counter_;
    const Status s = radio_seal_msg(h, m, identity_.key, out, cap, len);
    if (s != Status::ok) return s;
    if (counter_ == 0xFFFFFFFFu) {
      (void)new_epoch();
    } else {
      ++counter_;
    }
    return Status::ok;
  }
  /// Starts a new epoch of our own, persisted first. store_error: it could
  /// not be persisted and the radio is silent until the next boot (an
  /// unpersisted epoch could repeat after a reboot and let recordings replay).
  [[nodiscard]] Status new_epoch();

  // ---- receiving
  /// Takes up to max_frames frames from the radio into buf and hands each
  /// one's length to on_frame; a frame too long for buf is counted as
  /// radio_malformed. The bound keeps one poll short whatever the traffic.
  template <class OnFrame>
  void receive_each(Radio& radio, uint8_t* buf, size_t cap, size_t max_frames, OnFrame on_frame) {
    for (size_t i = 0; i < max_frames; ++i) {
      size_t len = 0;
      const Status s = radio.receive(buf, cap, &len);
      if (s == Status::not_found) break;
      if (s == Status::buffer_too_small) {
        stats_.count(proto::Stat::radio_malformed);
        continue;
      }
      if (s != Status::ok) break;
      on_frame(len);
    }
  }
  /// Tag, version, network and header kind. Counts radio_bad_tag or
  /// radio_malformed for a refused frame.
  [[nodiscard]] Status open(const uint8_t* frame, size_t len, proto::RadioHeader* h, const uint8_t** body,
                            size_t* body_len);
  /// Is (epoch, counter) newer than everything accepted from this peer?
  /// Counts radio_replayed when not. peer: the module id (coordinator) or 0.
  [[nodiscard]] Status check(size_t peer, const proto::RadioHeader& h);
  /// Accepts a checked, decoded frame: the peer's floor is on flash before
  /// the frame counts (a reboot right after accepting an unpersisted epoch
  /// would reopen it to replays). Counts radio_rx, or radio_malformed when the
  /// floor cannot be stored (the frame is then refused). *new_peer_epoch says
  /// whether the frame starts a newer epoch of a peer already heard.
  [[nodiscard]] Status accept(size_t peer, const proto::RadioHeader& h, bool* new_peer_epoch);

  // ---- provisioning
  /// Stores a new identity. The same (network, key) again keeps every window
  /// and floor (clearing them would let recordings of the running session
  /// replay); a new network clears them (old recordings no longer verify) and
  /// lets a corrupt epoch count start again from 0 (used from the next boot).
  /// The identity is saved first: a cut before the floors are cleared leaves
  /// floors that are too high (deaf for a while), never too low.
  /// *network_changed: the floors were cleared.
  [[nodiscard]] Status provision(const Identity& id, bool* network_changed);

  // ---- state
  bool provisioned() const { return provisioned_; }
  /// Trusted to listen: an identity and known floors.
  bool listening() const { return provisioned_ && floors_ok_; }
  /// Trusted to send: listening, and an epoch that is persisted.
  bool sending() const { return listening() && epoch_ok_; }
  bool epoch_persisted() const { return epoch_ok_; }
  bool floors_known() const { return floors_ok_; }
  uint32_t epoch() const { return epoch_; }
  uint8_t device_id() const { return identity_.device_id; }
  /// Highest epoch accepted from the peer and persisted (0: never heard).
  uint32_t peer_floor(size_t peer) const { return peer < kPeers ? floor_[peer] : 0; }
  /// Constant time: the key is compared whatever the first difference.
  bool same_network(const Identity& id) const;

 private:
  [[nodiscard]] Status save_floor(size_t peer, uint32_t epoch);
  [[nodiscard]] Status clear_floors();

  Store& store_;
  StatCounters& stats_;
  Identity identity_;
  bool provisioned_ = false;
  bool epoch_ok_ = true;
  bool floors_ok_ = true;
  uint32_t epoch_ = 0;
  uint32_t counter_ = 0;
  uint32_t floor_[kPeers] = {};
  ReplayGuard guard_[kPeers];
};

using CoordinatorSession = RadioSession<SessionRole::coordinator>;
using ModuleSession = RadioSession<SessionRole::module>;

}  // namespace sg
