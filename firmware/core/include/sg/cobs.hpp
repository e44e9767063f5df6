// Consistent Overhead Byte Stuffing: turns a buffer into one without 0x00 so
// that 0x00 can delimit serial frames. Blocks are `code, code-1 data bytes`;
// a code below 0xFF stands for a following zero except at the very end. A
// full 254-byte block that ends the input gets no empty block after it (the
// same bytes as the PyPI `cobs` package writes).
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/proto/status.hpp"

namespace sg {

/// Largest COBS encoding of len bytes.
inline constexpr size_t cobs_max_encoded(size_t len) { return len + len / 254 + 1; }

/// Encodes in[0..len) into out (no delimiter). in and out must not overlap,
/// except that in may start at least cobs_max_encoded(len) - len + 1 bytes after out
/// (encoding forward never overtakes the unread input then).
/// buffer_too_small when cap is too small (then out is unspecified).
[[nodiscard]] Status cobs_encode(const uint8_t* in, size_t len, uint8_t* out, size_t cap, size_t* out_len);

/// Decodes one frame (without its delimiter). out may equal in (in-place).
/// bad_frame on a 0x00 inside the frame or a block running past its end;
/// buffer_too_small when cap is too small.
[[nodiscard]] Status cobs_decode(const uint8_t* in, size_t len, uint8_t* out, size_t cap, size_t* out_len);

}  // namespace sg
