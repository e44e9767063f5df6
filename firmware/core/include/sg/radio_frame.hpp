// Authenticated radio frames (ESP-NOW payloads):
//   frame = radio_header (13 bytes) | body | tag:u64 LE
//   tag   = SipHash-2-4(network key, header | body)
// plus the replay rule: per sender, (epoch, counter) must strictly increase.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/proto/messages.hpp"
#include "sg/proto/status.hpp"

namespace sg {

/// Writes header | body | tag into out. bad_length if the frame would exceed
/// kMaxRadio, bad_field for an unlisted header kind, buffer_too_small if cap
/// is short. body may already sit at out + kRadioHeaderSize.
[[nodiscard]] Status radio_seal(const proto::RadioHeader& h, const uint8_t* body, size_t body_len,
                                const uint8_t key[16], uint8_t* out, size_t cap, size_t* len);

/// Seals a message; h.kind is set from M (the radio message id is its kind).
template <class M>
[[nodiscard]] Status radio_seal_msg(proto::RadioHeader h, const M& m, const uint8_t key[16], uint8_t* out,
                                    size_t cap, size_t* len) {
  if (out == nullptr || len == nullptr || cap < proto::kRadioHeaderSize + proto::kRadioTagSize) {
    return Status::buffer_too_small;
  }
  h.kind = static_cast<proto::RadioKind>(M::kId);
  size_t body_len = 0;
  size_t room = cap - proto::kRadioHeaderSize - proto::kRadioTagSize;
  if (room > proto::kMaxRadioBody) room = proto::kMaxRadioBody;
  const Status st = proto::encode(m, out + proto::kRadioHeaderSize, room, &body_len);
  if (st == Status::buffer_too_small && room == proto::kMaxRadioBody) return Status::bad_length;
  if (st != Status::ok) return st;
  return radio_seal(h, out + proto::kRadioHeaderSize, body_len, key, out, cap, len);
}

/// Checks a received frame: length (bad_length), version (bad_version),
/// network id (wrong_network), tag (bad_tag, constant-time compare), header
/// kind (unknown_message). On success fills *h and points *body into frame;
/// on failure touches no output. Replay is checked separately (ReplayGuard).
[[nodiscard]] Status radio_open(const uint8_t* frame, size_t len, const uint8_t key[16], uint16_t network_id,
                                proto::RadioHeader* h, const uint8_t** body, size_t* body_len);

/// Replay window of one sender: accepts only (epoch, counter) pairs that are
/// strictly greater (lexicographically) than the last accepted one, and no
/// epoch below the floor.
class ReplayGuard {
 public:
  /// ok if (epoch, counter) is newer than everything accepted, else replayed.
  [[nodiscard]] Status check(uint32_t epoch, uint32_t counter) const;
  /// Records an authenticated, checked frame; never moves backwards.
  void accept(uint32_t epoch, uint32_t counter);
  /// After a restart of the receiver: forget the last pair and refuse every
  /// epoch below min_epoch (the highest epoch persisted before the restart).
  void reset_floor(uint32_t min_epoch);
  bool has_last() const { return has_last_; }
  uint32_t last_epoch() const { return epoch_; }
  uint32_t last_counter() const { return counter_; }

 private:
  uint32_t floor_ = 0;
  uint32_t epoch_ = 0;
  uint32_t counter_ = 0;
  bool has_last_ = false;
};

}  // namespace sg
