// Serial link framing, host <-> device:
//   body  = version:u8 | msg_id:u8 | seq:u16 | payload | crc:u32   (little-endian)
//   frame = COBS(body) | 0x00
// crc is CRC-32C over everything before it; bodies longer than kMaxBody are
// rejected and the decoder resynchronises at the next 0x00.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/proto/messages.hpp"
#include "sg/proto/status.hpp"

namespace sg {

/// Largest encoded frame: COBS of the largest body plus the delimiter.
inline constexpr size_t kMaxSerialFrame = proto::kMaxBody + proto::kMaxBody / 254 + 2;

/// Buffer size serial_encode needs for a payload of payload_len bytes (never
/// more than kMaxSerialFrame for a payload the schema allows).
inline constexpr size_t serial_frame_capacity(size_t payload_len) {
  return payload_len + 8 + (payload_len + 8) / 254 + 2;
}

/// Writes COBS(body) and 0x00 into out. bad_length if the payload exceeds
/// kMaxSerialPayload, buffer_too_small if cap < serial_frame_capacity(len).
/// payload may point into out (it is moved before being framed).
[[nodiscard]] Status serial_encode(uint8_t msg_id, uint16_t seq, const uint8_t* payload, size_t len, uint8_t* out,
                                   size_t cap, size_t* out_len);

namespace detail {
inline constexpr size_t serial_body_shift(size_t body_len) { return body_len / 254 + 2; }
/// Frames a payload that already sits in out at out + body_at + header size
/// (body_at >= serial_body_shift of its body: any larger offset is as safe
/// for the in-place COBS pass), without moving it.
[[nodiscard]] Status serial_encode_in_place(uint8_t msg_id, uint16_t seq, size_t body_at, size_t len, uint8_t* out,
                                            size_t cap, size_t* out_len);
}  // namespace detail

/// Encodes a message straight into out (no second buffer on the stack).
/// cap >= serial_frame_capacity(M::kMaxSize) always suffices.
template <class M>
[[nodiscard]] Status serial_encode_msg(const M& m, uint16_t seq, uint8_t* out, size_t cap, size_t* out_len) {
  if (out == nullptr || out_len == nullptr) return Status::buffer_too_small;
  // The payload goes where the in-place COBS pass wants it for M's largest body.
  constexpr size_t shift =
      detail::serial_body_shift(M::kMaxSize + proto::kSerialHeaderSize + proto::kCrcSize) + proto::kSerialHeaderSize;
  if (cap < shift + proto::kCrcSize) return Status::buffer_too_small;
  size_t len = 0;
  const Status st = proto::encode(m, out + shift, cap - shift - proto::kCrcSize, &len);
  if (st != Status::ok) return st;
  return detail::serial_encode_in_place(M::kId, seq, shift - proto::kSerialHeaderSize, len, out, cap, out_len);
}

/// Byte-at-a-time frame decoder with resynchronisation at every 0x00.
class SerialDecoder {
 public:
  struct Frame {
    uint8_t version;         ///< protocol version byte (another one only with bad_version)
    uint8_t msg_id;
    uint16_t seq;
    const uint8_t* payload;  ///< valid until the next push()
    size_t len;
  };
  /// not_found while a frame is incomplete (and for an idle 0x00); ok when
  /// *frame holds a valid frame; bad_frame (COBS), bad_length (body shorter
  /// than 8 bytes or longer than kMaxBody), bad_crc or bad_version when the
  /// frame that just ended was rejected. With bad_version *frame is filled
  /// as well: the CRC held, so its seq can be answered.
  [[nodiscard]] Status push(uint8_t byte, Frame* frame);
  /// Forgets a partly received frame.
  void reset() {
    len_ = 0;
    overflow_ = false;
  }

 private:
  uint8_t buf_[kMaxSerialFrame - 1];  // encoded bytes, decoded in place at the delimiter
  size_t len_ = 0;
  bool overflow_ = false;
};

}  // namespace sg
