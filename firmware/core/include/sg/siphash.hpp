// SipHash-2-4 (Aumasson and Bernstein, 2012): a keyed 64-bit MAC, small and
// fast on a microcontroller. It authenticates every radio frame because
// ESP-NOW cannot encrypt broadcasts.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sg {

/// SipHash-2-4 of data[0..len) under a 128-bit key (k0 = key[0..8) LE,
/// k1 = key[8..16) LE). The 8 output bytes on the wire are this value LE.
uint64_t siphash24(const uint8_t key[16], const uint8_t* data, size_t len);

}  // namespace sg
