#include "sg/crc32c.hpp"

namespace sg {
namespace {

// One 256-entry table built at compile time: 1 KiB of flash, no start-up work,
// no mutable state.
struct Crc32cTable {
  uint32_t entry[256];
  constexpr Crc32cTable() : entry() {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : (c >> 1);
      entry[i] = c;
    }
  }
};

constexpr Crc32cTable kTable{};
static_assert(kTable.entry[1] == 0xF26B8303u, "CRC-32C table");

uint32_t step(uint32_t state, const uint8_t* data, size_t len) {
  for (size_t i = 0; i < len; ++i) state = kTable.entry[(state ^ data[i]) & 0xFFu] ^ (state >> 8);
  return state;
}

}  // namespace

uint32_t crc32c(const uint8_t* data, size_t len) {
  if (data == nullptr) return 0;  // CRC of nothing
  return step(0xFFFFFFFFu, data, len) ^ 0xFFFFFFFFu;
}

void Crc32c::update(const uint8_t* data, size_t len) {
  if (data != nullptr) state_ = step(state_, data, len);
}

}  // namespace sg
