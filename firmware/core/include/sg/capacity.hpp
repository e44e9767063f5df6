// Capacities per chip, in one place.
//
// The schema fixes the largest table the protocol can carry (128 nodes, 8192
// edges). A chip may hold less: the coordinator keeps two table blobs and the
// compiled table, about 17 bytes per edge, and must be allocated as one block.
// A build selects its profile with SG_CAPACITY_PROFILE (the ESP-IDF component
// sets it from IDF_TARGET; host builds, the emulator and the tests use the
// full protocol capacity). The device reports its capacity in the info reply,
// so the host refuses a larger table before sending a byte of it.
#pragma once

#include <cstddef>

#include "sg/proto/messages.hpp"

#define SG_CAPACITY_FULL 0
#define SG_CAPACITY_ESP32 1
#define SG_CAPACITY_ESP32S3 2
#define SG_CAPACITY_ESP32C6 3

#ifndef SG_CAPACITY_PROFILE
#define SG_CAPACITY_PROFILE SG_CAPACITY_FULL
#endif

namespace sg::capacity {

struct Profile {
  const char* chip;
  size_t max_edges;
  /// Largest sizeof(Coordinator) this chip's image accepts (compile-time
  /// check in the cross check and in the coordinator image).
  size_t coordinator_budget_bytes;
  /// Largest sizeof(Module) the module image accepts.
  size_t module_budget_bytes;
};

// Budgets. The classic ESP32's internal data RAM is split into regions; with
// Wi-Fi running, a single free block of about 110 KB is what boards
// typically offer (the boot log prints the real figure when an allocation
// fails). 96 KB keeps margin for the driver's own buffers. The S3 and the C6
// have 512 KB of SRAM in larger regions; 192 KB leaves the rest of the heap
// to Wi-Fi and the drivers.
#if SG_CAPACITY_PROFILE == SG_CAPACITY_FULL
inline constexpr Profile kActive{"host", proto::kMaxEdges, 0, 0};
#elif SG_CAPACITY_PROFILE == SG_CAPACITY_ESP32
inline constexpr Profile kActive{"esp32", 4096, 96 * 1024, 16 * 1024};
#elif SG_CAPACITY_PROFILE == SG_CAPACITY_ESP32S3
inline constexpr Profile kActive{"esp32s3", proto::kMaxEdges, 192 * 1024, 16 * 1024};
#elif SG_CAPACITY_PROFILE == SG_CAPACITY_ESP32C6
inline constexpr Profile kActive{"esp32c6", proto::kMaxEdges, 192 * 1024, 16 * 1024};
#else
#error "SG_CAPACITY_PROFILE names no known chip profile"
#endif

static_assert(kActive.max_edges > 0 && kActive.max_edges <= proto::kMaxEdges,
              "a chip cannot hold more edges than the protocol can carry");

}  // namespace sg::capacity
