// Persistent records shared by coordinator and module images: identity
// (device id, network id, key) and the u32 epochs. The emulator may write an
// identity straight into a module's Store with save_identity().
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/hal.hpp"

namespace sg {

struct Identity {
  uint8_t device_id = 0;   ///< module id (a coordinator ignores it)
  uint16_t network_id = 0;
  uint8_t key[kKeyBytes] = {};
};

/// Record layout: version u8 (1), device_id u8, network_id u16, key[16].
inline constexpr size_t kIdentityRecordBytes = 4 + kKeyBytes;

[[nodiscard]] Status save_identity(Store& store, const Identity& id);
/// not_found if never provisioned, store_error if the record is malformed.
[[nodiscard]] Status load_identity(Store& store, Identity* id);

[[nodiscard]] Status save_u32(Store& store, StoreKey key, uint32_t value);
/// not_found if absent, store_error if malformed.
[[nodiscard]] Status load_u32(Store& store, StoreKey key, uint32_t* value);

/// Overwrites the key bytes (called when an Identity copy is no longer needed).
void wipe_identity(Identity* id);

}  // namespace sg
