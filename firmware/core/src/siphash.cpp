#include "sg/siphash.hpp"

namespace sg {
namespace {

inline uint64_t rotl(uint64_t x, int b) { return (x << b) | (x >> (64 - b)); }

// Two 32-bit halves, each assembled from bytes: on a 32-bit core a byte loop
// into a 64-bit word costs a 64-bit shift per byte (a libgcc call at -Os).
inline uint32_t load32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}

inline uint64_t load64(const uint8_t* p) { return static_cast<uint64_t>(load32(p)) | (static_cast<uint64_t>(load32(p + 4)) << 32); }

struct State {
  uint64_t v0, v1, v2, v3;
  void round() {
    v0 += v1;
    v1 = rotl(v1, 13);
    v1 ^= v0;
    v0 = rotl(v0, 32);
    v2 += v3;
    v3 = rotl(v3, 16);
    v3 ^= v2;
    v0 += v3;
    v3 = rotl(v3, 21);
    v3 ^= v0;
    v2 += v1;
    v1 = rotl(v1, 17);
    v1 ^= v2;
    v2 = rotl(v2, 32);
  }
  void absorb(uint64_t m) {
    v3 ^= m;
    round();  // c = 2 compression rounds
    round();
    v0 ^= m;
  }
};

}  // namespace

uint64_t siphash24(const uint8_t key[16], const uint8_t* data, size_t len) {
  const uint64_t k0 = load64(key);
  const uint64_t k1 = load64(key + 8);
  // The initial constants spell "somepseudorandomlygeneratedbytes".
  State s{k0 ^ 0x736f6d6570736575ull, k1 ^ 0x646f72616e646f6dull, k0 ^ 0x6c7967656e657261ull,
          k1 ^ 0x7465646279746573ull};
  const size_t whole = len - (len % 8);
  for (size_t i = 0; i < whole; i += 8) s.absorb(load64(data + i));
  // Last block: the remaining bytes, zero padded, with len mod 256 in the top byte.
  uint8_t tail[8] = {};
  for (size_t i = whole; i < len; ++i) tail[i - whole] = data[i];
  tail[7] = static_cast<uint8_t>(len & 0xFFu);
  const uint64_t last = load64(tail);
  s.absorb(last);
  s.v2 ^= 0xFFu;
  for (int r = 0; r < 4; ++r) s.round();  // d = 4 finalisation rounds
  return s.v0 ^ s.v1 ^ s.v2 ^ s.v3;
}

}  // namespace sg
