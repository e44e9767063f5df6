// libFuzzer target: sg::radio_open, the radio body decoders and ReplayGuard.
// Input byte 0 picks a mode:
//   even: the rest is a raw received frame; with the harness key it must never
//         open (forging a SipHash-2-4 tag is not something a fuzzer does);
//   odd:  bytes 1..13 are a header, the rest a body; the harness seals it with
//         the right tag, so the fuzzer reaches the version/network/kind checks
//         and the body decoders, and the outcome is predicted and checked.
#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"
#include "sg/radio_frame.hpp"
#include "sg/siphash.hpp"

using namespace sg;

namespace {
const uint8_t kKey[16] = {0x3c, 0x11, 0x9a, 0x07, 0xee, 0x42, 0x5d, 0x80,
                          0x19, 0xc4, 0x6b, 0x2f, 0xd0, 0x73, 0xa8, 0x55};
constexpr uint16_t kNet = 0x2B7E;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  proto::RadioHeader h;
  const uint8_t* body = nullptr;
  size_t body_len = 0;
  if ((data[0] & 1) == 0) {
    const Status st = radio_open(data + 1, size - 1, kKey, kNet, &h, &body, &body_len);
    FUZZ_ASSERT(st != Status::ok);
    FUZZ_ASSERT(body == nullptr && body_len == 0);
    return 0;
  }
  if (size < 1 + proto::kRadioHeaderSize) return 0;
  static uint8_t frame[512];
  const size_t signed_len = size - 1;
  if (signed_len + proto::kRadioTagSize > sizeof frame) return 0;
  std::memcpy(frame, data + 1, signed_len);
  const uint64_t tag = siphash24(kKey, frame, signed_len);
  for (size_t i = 0; i < 8; ++i) frame[signed_len + i] = static_cast<uint8_t>(tag >> (8 * i));
  const size_t len = signed_len + proto::kRadioTagSize;
  const uint16_t net = static_cast<uint16_t>(frame[2] | (frame[3] << 8));
  const Status st = radio_open(frame, len, kKey, net, &h, &body, &body_len);
  Status want = Status::ok;
  if (len > proto::kMaxRadio) want = Status::bad_length;
  else if (frame[0] != proto::kRadioVersion) want = Status::bad_version;
  else if (!proto::is_valid(static_cast<proto::RadioKind>(frame[1]))) want = Status::unknown_message;
  FUZZ_ASSERT(st == want);
  if (st != Status::ok) return 0;
  FUZZ_ASSERT(body == frame + proto::kRadioHeaderSize && body_len == signed_len - proto::kRadioHeaderSize);
  // Any other network id must be refused before the tag is even looked at.
  const uint8_t* b2 = nullptr;
  size_t l2 = 0;
  proto::RadioHeader h2;
  FUZZ_ASSERT(radio_open(frame, len, kKey, static_cast<uint16_t>(net ^ 0x0100), &h2, &b2, &l2) == Status::wrong_network);
  fuzz::ReencodeCheck re{body, body_len};
  const Status bs = proto::visit_radio(static_cast<uint8_t>(h.kind), body, body_len, re);
  FUZZ_ASSERT(bs == proto::check_radio(static_cast<uint8_t>(h.kind), body, body_len));
  ReplayGuard g;
  FUZZ_ASSERT(g.check(h.epoch, h.counter) == Status::ok);
  g.accept(h.epoch, h.counter);
  FUZZ_ASSERT(g.check(h.epoch, h.counter) == Status::replayed);
  return 0;
}
