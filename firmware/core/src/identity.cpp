// Persistent records: identity and u32 epochs, with a version byte so that a
// record written by another layout is reported as corrupt, not misread.
#include "sg/identity.hpp"

#include "sg/bytes.hpp"

namespace sg {
namespace {
constexpr uint8_t kIdentityVersion = 1;
}

Status save_identity(Store& store, const Identity& id) {
  uint8_t rec[kIdentityRecordBytes];
  rec[0] = kIdentityVersion;
  rec[1] = id.device_id;
  store_u16(rec + 2, id.network_id);
  copy_bytes(rec + 4, id.key, kKeyBytes);
  const Status s = store.save(StoreKey::identity, rec, sizeof rec);
  fill_bytes(rec, 0, sizeof rec);
  return s == Status::ok ? Status::ok : Status::store_error;
}

Status load_identity(Store& store, Identity* id) {
  uint8_t rec[kIdentityRecordBytes + 1];
  size_t len = 0;
  const Status s = store.load(StoreKey::identity, rec, sizeof rec, &len);
  if (s == Status::not_found) return Status::not_found;
  Status result = Status::store_error;
  if (s == Status::ok && len == kIdentityRecordBytes && rec[0] == kIdentityVersion) {
    id->device_id = rec[1];
    id->network_id = load_u16(rec + 2);
    copy_bytes(id->key, rec + 4, kKeyBytes);
    result = Status::ok;
  }
  fill_bytes(rec, 0, sizeof rec);
  return result;
}

Status save_u32(Store& store, StoreKey key, uint32_t value) {
  uint8_t rec[4];
  store_u32(rec, value);
  return store.save(key, rec, sizeof rec) == Status::ok ? Status::ok : Status::store_error;
}

Status load_u32(Store& store, StoreKey key, uint32_t* value) {
  uint8_t rec[5];
  size_t len = 0;
  const Status s = store.load(key, rec, sizeof rec, &len);
  if (s == Status::not_found) return Status::not_found;
  if (s != Status::ok || len != 4) return Status::store_error;
  *value = load_u32(rec);
  return Status::ok;
}

void wipe_identity(Identity* id) {
  // volatile so the compiler cannot drop the wipe of a dead object
  volatile uint8_t* p = id->key;
  for (size_t i = 0; i < kKeyBytes; ++i) p[i] = 0;
}

}  // namespace sg
