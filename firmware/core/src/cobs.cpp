#include "sg/cobs.hpp"

namespace sg {

Status cobs_encode(const uint8_t* in, size_t len, uint8_t* out, size_t cap, size_t* out_len) {
  if (out_len == nullptr || out == nullptr || (in == nullptr && len != 0)) return Status::buffer_too_small;
  if (cap < 1) return Status::buffer_too_small;
  size_t code_pos = 0;  // where the current block's code goes
  size_t o = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < len; ++i) {
    const uint8_t b = in[i];  // read before any write that could reach it
    if (b == 0) {
      out[code_pos] = code;
      if (o >= cap) return Status::buffer_too_small;
      code_pos = o++;
      code = 1;
      continue;
    }
    if (o >= cap) return Status::buffer_too_small;
    out[o++] = b;
    if (++code == 0xFF) {
      out[code_pos] = code;
      code = 1;
      if (i + 1 < len) {  // a full block at the very end needs no empty block after it
        if (o >= cap) return Status::buffer_too_small;
        code_pos = o++;
      } else {
        *out_len = o;
        return Status::ok;
      }
    }
  }
  out[code_pos] = code;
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
