// The little runtime a freestanding rv32 benchmark program needs: the three
// memory functions the core may call, and the C++ ABI symbols that virtual
// destructors and abstract classes make the compiler reference. There is no
// heap, so anything that would free memory is a bug and ends the program.
//
// Built with -fno-builtin so that these loops are not turned back into calls
// to themselves. Word-sized copies when both pointers allow it, as the
// chip's ROM routines do; counts of frame sealing and telemetry include them.
#include <stddef.h>
#include <stdint.h>

extern "C" {

[[noreturn]] void sg_rt_exit(int code);

void* memcpy(void* dst, const void* src, size_t n) {
  uint8_t* d = static_cast<uint8_t*>(dst);
  const uint8_t* s = static_cast<const uint8_t*>(src);
  if (((reinterpret_cast<uintptr_t>(d) | reinterpret_cast<uintptr_t>(s)) & 3u) == 0) {
    for (; n >= 4; n -= 4, d += 4, s += 4) *reinterpret_cast<uint32_t*>(d) = *reinterpret_cast<const uint32_t*>(s);
  }
  for (; n > 0; --n) *d++ = *s++;
  return dst;
}

void* memmove(void* dst, const void* src, size_t n) {
  uint8_t* d = static_cast<uint8_t*>(dst);
  const uint8_t* s = static_cast<const uint8_t*>(src);
  if (d <= s || d >= s + n) return memcpy(dst, src, n);
  while (n > 0) {  // overlapping with dst after src: copy from the end
    --n;
    d[n] = s[n];
  }
  return dst;
}

void* memset(void* dst, int value, size_t n) {
  uint8_t* d = static_cast<uint8_t*>(dst);
  const uint8_t b = static_cast<uint8_t>(value);
  if ((reinterpret_cast<uintptr_t>(d) & 3u) == 0) {
    const uint32_t w = 0x01010101u * b;
    for (; n >= 4; n -= 4, d += 4) *reinterpret_cast<uint32_t*>(d) = w;
  }
  for (; n > 0; --n) *d++ = b;
  return dst;
}

void __cxa_pure_virtual() { sg_rt_exit(90); }

}  // extern "C"

void operator delete(void*) noexcept { sg_rt_exit(91); }
void operator delete(void*, size_t) noexcept { sg_rt_exit(91); }
