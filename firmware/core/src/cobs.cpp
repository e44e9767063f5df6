#include "sg/cobs.hpp"

namespace sg {

Status cobs_encode(const uint8_t* in, size_t len, uint8_t* out, size_t cap, size_t* out_len) {
  if (out_len == nullptr || out == nullptr || (in == nullptr && len != 0)) return Status::buffer_too_small;
  if (cap < 1) return Status::buffer_too_small;
  // Block by block: a block is up to 254 non-zero bytes after its code byte.
  // The room for a whole block is checked once, so the per-byte loop only
  // copies and looks for the zero that ends the block (the telemetry of a
  // full table is about a kilobyte per tick). Reading each byte before the
  // write that could reach it keeps in-place encoding (out below in) valid.
  size_t i = 0;
  size_t o = 0;
  for (;;) {
    const size_t code_pos = o++;
    const size_t room = cap - o;  // o <= cap: checked below before every block
    size_t run = len - i;
    if (run > 254) run = 254;
    size_t n = 0;
    bool zero = false;
    if (run <= room) {
      while (n < run) {
        const uint8_t b = in[i + n];
        if (b == 0) {
          zero = true;
          break;
        }
        out[o + n] = b;
        ++n;
      }
    } else {  // near the end of the buffer: byte by byte, failing where it no longer fits
      while (n < run) {
        const uint8_t b = in[i + n];
        if (b == 0) {
          zero = true;
          break;
        }
        if (n >= room) return Status::buffer_too_small;
        out[o + n] = b;
        ++n;
      }
    }
    out[code_pos] = static_cast<uint8_t>(n + 1);
    o += n;
    i += n;
    if (zero) {
      ++i;  // the zero is the block's end, said by its code
      if (o >= cap) return Status::buffer_too_small;
      continue;
    }
    if (n == 254 && i < len) {  // a full block with more to come: the next block starts here
      if (o >= cap) return Status::buffer_too_small;
      continue;
    }
    break;
  }
  *out_len = o;
  return Status::ok;
}

Status cobs_decode(const uint8_t* in, size_t len, uint8_t* out, size_t cap, size_t* out_len) {
  if (out_len == nullptr || (in == nullptr && len != 0)) return Status::bad_frame;
  size_t i = 0;
  size_t o = 0;  // never passes i, so decoding in place is safe
  while (i < len) {
    const uint8_t code = in[i++];
    if (code == 0) return Status::bad_frame;
    const size_t n = static_cast<size_t>(code) - 1;
    if (n > len - i) return Status::bad_frame;
    if (n > cap - o) return Status::buffer_too_small;
    for (size_t k = 0; k < n; ++k) {
      const uint8_t b = in[i + k];
      if (b == 0) return Status::bad_frame;
      out[o + k] = b;
    }
    i += n;
    o += n;
    if (code != 0xFF && i < len) {
      if (o >= cap) return Status::buffer_too_small;
      out[o++] = 0;
    }
  }
  *out_len = o;
  return Status::ok;
}

}  // namespace sg
