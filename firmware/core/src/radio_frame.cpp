#include "sg/radio_frame.hpp"

#include <cstring>

#include "sg/siphash.hpp"

namespace sg {

using proto::kMaxRadio;
using proto::kRadioHeaderSize;
using proto::kRadioTagSize;

Status radio_seal(const proto::RadioHeader& h, const uint8_t* body, size_t body_len, const uint8_t key[16],
                  uint8_t* out, size_t cap, size_t* len) {
  if (out == nullptr || len == nullptr || key == nullptr || (body == nullptr && body_len != 0)) {
    return Status::buffer_too_small;
  }
  if (body_len > kMaxRadio - kRadioHeaderSize - kRadioTagSize) return Status::bad_length;
  const size_t total = kRadioHeaderSize + body_len + kRadioTagSize;
  if (cap < total) return Status::buffer_too_small;
  if (body_len) std::memmove(out + kRadioHeaderSize, body, body_len);
  size_t hl = 0;
  const Status st = proto::encode(h, out, kRadioHeaderSize, &hl);
  if (st != Status::ok) return st;
  const uint64_t tag = siphash24(key, out, kRadioHeaderSize + body_len);
  for (size_t i = 0; i < kRadioTagSize; ++i) out[kRadioHeaderSize + body_len + i] = static_cast<uint8_t>(tag >> (8 * i));
  *len = total;
  return Status::ok;
}

Status radio_open(const uint8_t* frame, size_t len, const uint8_t key[16], uint16_t network_id,
                  proto::RadioHeader* h, const uint8_t** body, size_t* body_len) {
  if (frame == nullptr || key == nullptr || h == nullptr || body == nullptr || body_len == nullptr) {
    return Status::bad_length;
  }
  if (len < kRadioHeaderSize + kRadioTagSize || len > kMaxRadio) return Status::bad_length;
  if (frame[0] != proto::kRadioVersion) return Status::bad_version;
  const uint16_t net = static_cast<uint16_t>(frame[2] | (frame[3] << 8));
  if (net != network_id) return Status::wrong_network;
  const size_t signed_len = len - kRadioTagSize;
  const uint64_t tag = siphash24(key, frame, signed_len);
  // Constant time: the loop looks at every byte whatever the first difference.
  uint8_t diff = 0;
  for (size_t i = 0; i < kRadioTagSize; ++i) diff |= static_cast<uint8_t>(frame[signed_len + i] ^ (tag >> (8 * i)));
  if (diff != 0) return Status::bad_tag;
  if (!proto::is_valid(static_cast<proto::RadioKind>(frame[1]))) return Status::unknown_message;
  proto::RadioHeader parsed;
  const Status st = proto::decode(frame, kRadioHeaderSize, &parsed);
  if (st != Status::ok) return st;
  *h = parsed;
  *body = frame + kRadioHeaderSize;
  *body_len = signed_len - kRadioHeaderSize;
  return Status::ok;
}

Status ReplayGuard::check(uint32_t epoch, uint32_t counter) const {
  if (epoch < floor_) return Status::replayed;
  if (has_last_ && (epoch < epoch_ || (epoch == epoch_ && counter <= counter_))) return Status::replayed;
  return Status::ok;
}

void ReplayGuard::accept(uint32_t epoch, uint32_t counter) {
  if (check(epoch, counter) != Status::ok) return;
  epoch_ = epoch;
  counter_ = counter;
  has_last_ = true;
}

void ReplayGuard::reset_floor(uint32_t min_epoch) {
  floor_ = min_epoch;
  has_last_ = false;
  epoch_ = 0;
  counter_ = 0;
}

}  // namespace sg
