// RadioSession: identity, epochs, per-peer replay floors and the counting of
// refused frames, shared by the coordinator and the modules.
#include "sg/radio_session.hpp"

#include "sg/bytes.hpp"

namespace sg {
namespace {

// The coordinator's floors: version u8 (1), then u32 per module slot. A slot
// never heard holds 0. A module's coordinator floor is a plain u32 record, its
// neighbours' floors a record of the coordinator's layout.
constexpr uint8_t kModuleEpochsVersion = 1;
constexpr size_t kModuleEpochsBytes = 1 + 4 * kMaxModules;

// Loads a per-module floor record into floor[0..kMaxModules); not_found
// leaves zeros.
Status load_epochs_record(Store& store, StoreKey key, uint32_t* floor) {
  uint8_t rec[kModuleEpochsBytes + 1];
  size_t len = 0;
  const Status s = store.load(key, rec, sizeof rec, &len);
  if (s != Status::ok && s != Status::not_found) return Status::store_error;
  if (s == Status::ok) {
    if (len != kModuleEpochsBytes || rec[0] != kModuleEpochsVersion) return Status::store_error;
    for (size_t p = 0; p < kMaxModules; ++p) floor[p] = load_u32(rec + 1 + 4 * p);
  }
  return Status::ok;
}

Status save_epochs_record(Store& store, StoreKey key, const uint32_t* floor, size_t peer, uint32_t epoch) {
  uint8_t rec[kModuleEpochsBytes];
  rec[0] = kModuleEpochsVersion;
  for (size_t p = 0; p < kMaxModules; ++p) store_u32(rec + 1 + 4 * p, p == peer ? epoch : floor[p]);
  return store.save(key, rec, sizeof rec) == Status::ok ? Status::ok : Status::store_error;
}

}  // namespace

template <SessionRole R>
Status RadioSession<R>::load_identity() {
  const Status s = sg::load_identity(store_, &identity_);
  provisioned_ = s == Status::ok;
  return s;
}

template <SessionRole R>
Status RadioSession<R>::load_floors() {
  for (size_t p = 0; p < kPeers; ++p) {
    floor_[p] = 0;
    guard_[p] = ReplayGuard{};
  }
  floors_ok_ = false;
  if constexpr (R == SessionRole::module) {
    uint32_t v = 0;
    const Status s = load_u32(store_, StoreKey::peer_epoch, &v);
    if (s != Status::ok && s != Status::not_found) return Status::store_error;
    floor_[0] = s == Status::ok ? v : 0;
    if (load_epochs_record(store_, StoreKey::neighbour_epochs, floor_ + 1) != Status::ok) return Status::store_error;
  } else {
    if (load_epochs_record(store_, StoreKey::module_epochs, floor_) != Status::ok) return Status::store_error;
  }
  // Strictly newer sessions only: the epoch that was current before our
  // restart may have been recorded in full.
  for (size_t p = 0; p < kPeers; ++p) {
    if (floor_[p] != 0) guard_[p].reset_floor(floor_[p] + 1);
  }
  floors_ok_ = true;
  return Status::ok;
}

template <SessionRole R>
BootEpoch RadioSession<R>::start_boot_epoch(uint32_t first_counter) {
  uint32_t boot = 0;
  const Status be = load_u32(store_, StoreKey::boot_epoch, &boot);
  epoch_ = boot + 1;
  counter_ = first_counter;
  epoch_ok_ = be != Status::store_error;
  if (!epoch_ok_) return BootEpoch::record_corrupt;
  if (save_u32(store_, StoreKey::boot_epoch, epoch_) != Status::ok) {
    epoch_ok_ = false;
    return BootEpoch::not_saved;
  }
  return BootEpoch::fresh;
}

template <SessionRole R>
Status RadioSession<R>::new_epoch() {
  ++epoch_;
  counter_ = 0;
  if (save_u32(store_, StoreKey::boot_epoch, epoch_) != Status::ok) {
    epoch_ok_ = false;
    return Status::store_error;
  }
  return Status::ok;
}

template <SessionRole R>
Status RadioSession<R>::open(const uint8_t* frame, size_t len, proto::RadioHeader* h, const uint8_t** body,
                          size_t* body_len) {
  const Status s = radio_open(frame, len, identity_.key, identity_.network_id, h, body, body_len);
  if (s == Status::bad_tag) {
    stats_.count(proto::Stat::radio_bad_tag);
  } else if (s != Status::ok) {
    stats_.count(proto::Stat::radio_malformed);
  }
  return s;
}

template <SessionRole R>
Status RadioSession<R>::check(size_t peer, const proto::RadioHeader& h) {
  if (peer >= kPeers || guard_[peer].check(h.epoch, h.counter) != Status::ok) {
    stats_.count(proto::Stat::radio_replayed);
    return Status::replayed;
  }
  return Status::ok;
}

template <SessionRole R>
Status RadioSession<R>::accept(size_t peer, const proto::RadioHeader& h, bool* new_peer_epoch) {
  if (check(peer, h) != Status::ok) return Status::replayed;
  if (h.epoch > floor_[peer] && save_floor(peer, h.epoch) != Status::ok) {
    stats_.count(proto::Stat::radio_malformed);
    return Status::store_error;
  }
  ReplayGuard& g = guard_[peer];
  if (new_peer_epoch != nullptr) *new_peer_epoch = g.has_last() && h.epoch > g.last_epoch();
  g.accept(h.epoch, h.counter);
  stats_.count(proto::Stat::radio_rx);
  return Status::ok;
}

template <SessionRole R>
Status RadioSession<R>::save_floor(size_t peer, uint32_t epoch) {
  if constexpr (R == SessionRole::module) {
    if (peer == 0) {
      if (save_u32(store_, StoreKey::peer_epoch, epoch) != Status::ok) return Status::store_error;
    } else if (save_epochs_record(store_, StoreKey::neighbour_epochs, floor_ + 1, peer - 1, epoch) != Status::ok) {
      return Status::store_error;
    }
  } else {
    if (save_epochs_record(store_, StoreKey::module_epochs, floor_, peer, epoch) != Status::ok) return Status::store_error;
  }
  floor_[peer] = epoch;
  return Status::ok;
}

template <SessionRole R>
Status RadioSession<R>::clear_floors() {
  Status s = Status::ok;
  if constexpr (R == SessionRole::module) {
    s = save_u32(store_, StoreKey::peer_epoch, 0);
    // A neighbour record exists only once distributed mode heard a module.
    uint8_t probe[kModuleEpochsBytes + 1];
    size_t len = 0;
    if (s == Status::ok && store_.load(StoreKey::neighbour_epochs, probe, sizeof probe, &len) != Status::not_found) {
      const uint32_t zeros[kMaxModules] = {};
      s = save_epochs_record(store_, StoreKey::neighbour_epochs, zeros, kMaxModules, 0);
    }
  } else {
    uint8_t rec[kModuleEpochsBytes] = {};
    rec[0] = kModuleEpochsVersion;
    if (store_.save(StoreKey::module_epochs, rec, sizeof rec) != Status::ok) s = Status::store_error;
  }
  if (s != Status::ok) return Status::store_error;
  for (size_t p = 0; p < kPeers; ++p) {
    floor_[p] = 0;
    guard_[p] = ReplayGuard{};
  }
  floors_ok_ = true;
  return Status::ok;
}

template <SessionRole R>
Status RadioSession<R>::provision(const Identity& id, bool* network_changed) {
  *network_changed = false;
  const bool same = provisioned_ && same_network(id);
  Status s = save_identity(store_, id);
  if (s == Status::ok && !same) {
    s = clear_floors();
    if (s == Status::ok) *network_changed = true;
  }
  if (s == Status::ok && !same && !epoch_ok_) s = save_u32(store_, StoreKey::boot_epoch, 0);
  if (s != Status::ok) return Status::store_error;
  identity_ = id;
  provisioned_ = true;
  return Status::ok;
}

template <SessionRole R>
bool RadioSession<R>::same_network(const Identity& id) const {
  uint8_t diff = 0;
  for (size_t i = 0; i < kKeyBytes; ++i) diff |= static_cast<uint8_t>(id.key[i] ^ identity_.key[i]);
  return diff == 0 && id.network_id == identity_.network_id;
}

template class RadioSession<SessionRole::coordinator>;
template class RadioSession<SessionRole::module>;

}  // namespace sg
