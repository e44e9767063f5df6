#include "sg/serial_frame.hpp"

#include <cstring>

#include "sg/cobs.hpp"
#include "sg/crc32c.hpp"

namespace sg {

using proto::kCrcSize;
using proto::kMaxBody;
using proto::kSerialHeaderSize;

Status serial_encode(uint8_t msg_id, uint16_t seq, const uint8_t* payload, size_t len, uint8_t* out, size_t cap,
                     size_t* out_len) {
  if (out == nullptr || out_len == nullptr || (payload == nullptr && len != 0)) return Status::buffer_too_small;
  if (len > proto::kMaxSerialPayload) return Status::bad_length;
  const size_t body_len = len + kSerialHeaderSize + kCrcSize;
  const size_t shift = detail::serial_body_shift(body_len);
  if (cap < shift + body_len) return Status::buffer_too_small;
  // Place the body at out + shift; the forward COBS pass then never overtakes it.
  if (len) std::memmove(out + shift + kSerialHeaderSize, payload, len);
  return detail::serial_encode_in_place(msg_id, seq, shift, len, out, cap, out_len);
}

Status detail::serial_encode_in_place(uint8_t msg_id, uint16_t seq, size_t body_at, size_t len, uint8_t* out,
                                      size_t cap, size_t* out_len) {
  if (out == nullptr || out_len == nullptr) return Status::buffer_too_small;
  if (len > proto::kMaxSerialPayload) return Status::bad_length;
  const size_t body_len = len + kSerialHeaderSize + kCrcSize;
  if (body_at < serial_body_shift(body_len) || cap < body_at + body_len) return Status::buffer_too_small;
  uint8_t* body = out + body_at;
  body[0] = proto::kProtocolVersion;
  body[1] = msg_id;
  body[2] = static_cast<uint8_t>(seq);
  body[3] = static_cast<uint8_t>(seq >> 8);
  const uint32_t crc = crc32c(body, body_len - kCrcSize);
  for (size_t i = 0; i < 4; ++i) body[body_len - kCrcSize + i] = static_cast<uint8_t>(crc >> (8 * i));
  size_t n = 0;
  const Status st = cobs_encode(body, body_len, out, cap - 1, &n);
  if (st != Status::ok) return st;
  out[n] = 0x00;
  *out_len = n + 1;
  return Status::ok;
}

Status SerialDecoder::push(uint8_t byte, Frame* frame) {
  if (byte != 0x00) {
    if (overflow_) return Status::not_found;
    if (len_ == sizeof buf_) {
      overflow_ = true;  // drop everything up to the next delimiter
      return Status::not_found;
    }
    buf_[len_++] = byte;
    return Status::not_found;
  }
  const size_t n = len_;
  const bool dropped = overflow_;
  reset();
  if (dropped) return Status::bad_length;
  if (n == 0) return Status::not_found;  // idle delimiter: senders may flush with 0x00
  size_t body_len = 0;
  if (cobs_decode(buf_, n, buf_, sizeof buf_, &body_len) != Status::ok) return Status::bad_frame;
  if (body_len < kSerialHeaderSize + kCrcSize || body_len > kMaxBody) return Status::bad_length;
  const size_t crc_at = body_len - kCrcSize;
  uint32_t wire_crc = 0;
  for (size_t i = 0; i < 4; ++i) wire_crc |= static_cast<uint32_t>(buf_[crc_at + i]) << (8 * i);
  if (crc32c(buf_, crc_at) != wire_crc) return Status::bad_crc;
  const Status result = buf_[0] == proto::kProtocolVersion ? Status::ok : Status::bad_version;
  if (frame == nullptr) return result;
  frame->version = buf_[0];
  frame->msg_id = buf_[1];
  frame->seq = static_cast<uint16_t>(buf_[2] | (buf_[3] << 8));
  frame->payload = buf_ + kSerialHeaderSize;
  frame->len = crc_at - kSerialHeaderSize;
  return result;
}

}  // namespace sg
