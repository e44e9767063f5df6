// sg::Store on NVS with a second line of defence against torn writes.
//
// Every record lives in two NVS blobs ("slots"). A save writes the slot that
// does NOT hold the current value, stamped with sequence = current + 1 and a
// CRC-32C over sequence, length and data, then commits. A load validates both
// slots and returns the valid one with the newer sequence. So a power cut at
// any byte of a save leaves the previous value readable: the written slot
// fails its CRC (or keeps its old, older sequence) and the other is untouched.
#pragma once

#include <cstddef>
#include <cstdint>

#include "esp_err.h"
#include "sg/hal.hpp"

namespace sg::esp {

inline constexpr size_t kStoreMaxRecord = 3072;  ///< calibration of 128 legs x 16 B fits
inline constexpr size_t kStoreHeaderBytes = 16;

struct StoreConfig {
  const char* nvs_namespace = "syncgraph";  ///< at most 15 characters
};

struct NvsStore;
using StoreHandle = NvsStore*;

/// Opens the namespace. nvs_flash_init must have succeeded (platform_init does it).
esp_err_t store_create(const StoreConfig& config, StoreHandle* ret);
esp_err_t store_delete(StoreHandle store);
Store& store_interface(StoreHandle store);

/// CRC-32C (Castagnoli), bitwise: small and dependency-free; records are tiny.
uint32_t store_crc32c(const uint8_t* data, size_t len, uint32_t crc = 0);

}  // namespace sg::esp
