// Byte helpers for the core. The cross-compiled core has no C library, so
// copies go through the compiler builtins (which lower to memcpy/memset at
// worst, the only library symbols the core may need).
#pragma once

#include <cstddef>
#include <cstdint>

namespace sg {

inline void copy_bytes(void* dst, const void* src, size_t n) { __builtin_memcpy(dst, src, n); }
inline void fill_bytes(void* dst, uint8_t value, size_t n) { __builtin_memset(dst, value, n); }

inline uint16_t load_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
inline uint32_t load_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}
inline float load_f32(const uint8_t* p) {
  const uint32_t bits = load_u32(p);
  float f;
  copy_bytes(&f, &bits, sizeof f);
  return f;
}
inline void store_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void store_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline void store_f32(uint8_t* p, float f) {
  uint32_t bits;
  copy_bytes(&bits, &f, sizeof bits);
  store_u32(p, bits);
}

}  // namespace sg

namespace sg {

/// Copies a NUL-terminated text into a wire string, truncated to its capacity.
template <class S>
inline void set_text(S* out, const char* text) {
  size_t n = 0;
  while (text != nullptr && text[n] != '\0' && n < S::kCapacity) {
    out->data[n] = text[n];
    ++n;
  }
  out->size = static_cast<uint8_t>(n);
}

}  // namespace sg
