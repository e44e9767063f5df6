// Shared bits of the libFuzzer harnesses. A harness aborts (so libFuzzer
// reports a crash) whenever an invariant of the protocol layer breaks, not
// only on memory errors.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "sg/hal.hpp"
#include "sg/proto/messages.hpp"

#define FUZZ_ASSERT(cond)                                                 \
  do {                                                                    \
    if (!(cond)) {                                                        \
      std::fprintf(stderr, "invariant failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
      std::abort();                                                       \
    }                                                                     \
  } while (0)

namespace fuzz {

// Re-encodes whatever decoded and checks it gives back exactly the input:
// decoding is exact, so anything else is a codec bug.
struct ReencodeCheck {
  const uint8_t* data;
  size_t len;
  template <class M>
  void operator()(const M& m) const {
    static uint8_t out[2048];
    size_t n = 0;
    FUZZ_ASSERT(sg::proto::encode(m, out, sizeof out, &n) == sg::Status::ok);
    FUZZ_ASSERT(n == len);
    FUZZ_ASSERT(n == 0 || std::memcmp(out, data, n) == 0);
  }
};

/// A store in RAM, emptied by assigning a fresh one before each input.
struct MemoryStore final : sg::Store {
  uint8_t data[8][3072];
  size_t len[8] = {};
  bool has[8] = {};
  sg::Status load(sg::StoreKey k, uint8_t* buf, size_t cap, size_t* n) override {
    const size_t i = static_cast<size_t>(k) % 8;
    if (!has[i]) return sg::Status::not_found;
    if (len[i] > cap) return sg::Status::buffer_too_small;
    std::memcpy(buf, data[i], len[i]);
    *n = len[i];
    return sg::Status::ok;
  }
  sg::Status save(sg::StoreKey k, const uint8_t* d, size_t n) override {
    const size_t i = static_cast<size_t>(k) % 8;
    if (n > sizeof data[i]) return sg::Status::store_error;
    std::memcpy(data[i], d, n);
    len[i] = n;
    has[i] = true;
    return sg::Status::ok;
  }
};

}  // namespace fuzz
