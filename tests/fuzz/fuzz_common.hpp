// Shared bits of the libFuzzer harnesses. A harness aborts (so libFuzzer
// reports a crash) whenever an invariant of the protocol layer breaks, not
// only on memory errors.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>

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

}  // namespace fuzz
