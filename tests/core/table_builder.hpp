// Builds graph-table blobs for tests, byte by byte from the schema layout,
// so the tests do not depend on the parser they check.
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

namespace sgtest {

struct TestEdge {
  uint8_t src;
  uint8_t dst;
  float weight;
};

inline void put16(std::vector<uint8_t>& b, uint16_t v) {
  b.push_back(static_cast<uint8_t>(v));
  b.push_back(static_cast<uint8_t>(v >> 8));
}
inline void put32(std::vector<uint8_t>& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

inline std::vector<uint8_t> make_table(uint8_t modules, uint32_t tick_us, const std::vector<uint16_t>& bases,
                                       const std::vector<TestEdge>& edges) {
  std::vector<uint8_t> b;
  b.push_back(1);  // TABLE_FORMAT
  b.push_back(modules);
  put16(b, 0);
  put32(b, tick_us);
  put16(b, static_cast<uint16_t>(edges.size()));
  for (uint16_t base : bases) put16(b, base);
  for (const TestEdge& e : edges) {
    b.push_back(e.src);
    b.push_back(e.dst);
    uint32_t bits;
    std::memcpy(&bits, &e.weight, 4);
    put32(b, bits);
  }
  return b;
}

}  // namespace sgtest
