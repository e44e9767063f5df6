// CRC-32C (Castagnoli): reflected polynomial 0x82F63B78, init and final xor
// 0xFFFFFFFF. Check value: crc32c("123456789") == 0xE3069283. Protects every
// serial body and is the hash of a graph table.
#pragma once

#include <cstddef>
#include <cstdint>

namespace sg {

/// CRC-32C of one buffer.
uint32_t crc32c(const uint8_t* data, size_t len);

/// Incremental CRC-32C: update() any number of times, value() at any point.
class Crc32c {
 public:
  void update(const uint8_t* data, size_t len);
  uint32_t value() const { return state_ ^ 0xFFFFFFFFu; }
  void reset() { state_ = 0xFFFFFFFFu; }

 private:
  uint32_t state_ = 0xFFFFFFFFu;
};

}  // namespace sg
