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
#include <cstdint>

#include "sg/proto/messages.hpp"

#define SG_CAPACITY_FULL 0
#define SG_CAPACITY_ESP32 1
#define SG_CAPACITY_ESP32S3 2
#define SG_CAPACITY_ESP32C6 3

#ifndef SG_CAPACITY_PROFILE
#define SG_CAPACITY_PROFILE SG_CAPACITY_FULL
#endif

namespace sg {

/// Arithmetic of the law: IEEE single precision, or the integer law
/// (law_fixed.hpp) for chips whose float operations are library calls.
enum class LawArithmetic : uint8_t { float32 = 0, fixed_q14 = 1 };

}  // namespace sg

namespace sg::capacity {

struct Profile {
  const char* chip;
  size_t max_edges;
  /// The law the coordinator runs by default on this chip.
  LawArithmetic law;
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
// have 512 KB of SRAM in larger regions; 192 KB (224 KB on the C6, whose
// coordinator also holds the integer law's weights, 4 bytes per edge) leaves
// the rest of the heap to Wi-Fi and the drivers.
// Law: the classic ESP32 and the S3 have a single-precision FPU and run the
// float law (and hold no integer weights); the C6's rv32imac core has none
// and runs the integer law. Host builds hold both, for the emulator's
// comparison of the two.
#if SG_CAPACITY_PROFILE == SG_CAPACITY_FULL
#define SG_HAS_FIXED_LAW 1
inline constexpr Profile kActive{"host", proto::kMaxEdges, LawArithmetic::float32, 0, 0};
#elif SG_CAPACITY_PROFILE == SG_CAPACITY_ESP32
#define SG_HAS_FIXED_LAW 0
inline constexpr Profile kActive{"esp32", 4096, LawArithmetic::float32, 96 * 1024, 16 * 1024};
#elif SG_CAPACITY_PROFILE == SG_CAPACITY_ESP32S3
#define SG_HAS_FIXED_LAW 0
inline constexpr Profile kActive{"esp32s3", proto::kMaxEdges, LawArithmetic::float32, 192 * 1024, 16 * 1024};
#elif SG_CAPACITY_PROFILE == SG_CAPACITY_ESP32C6
#define SG_HAS_FIXED_LAW 1
inline constexpr Profile kActive{"esp32c6", proto::kMaxEdges, LawArithmetic::fixed_q14, 224 * 1024, 16 * 1024};
#else
#error "SG_CAPACITY_PROFILE names no known chip profile"
#endif

static_assert(kActive.max_edges > 0 && kActive.max_edges <= proto::kMaxEdges,
              "a chip cannot hold more edges than the protocol can carry");

}  // namespace sg::capacity
