// libFuzzer target: the serial frame decoder and the payload decoders.
// Input byte 0 picks a mode:
//   even: the rest is a raw byte stream fed to sg::SerialDecoder;
//   odd:  bytes 1..3 are msg_id and seq, the rest a payload; the harness frames
//         it itself (valid COBS and CRC) so the fuzzer reaches the payload
//         decoders, and checks the decoder returns exactly that frame.
#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"
#include "sg/serial_frame.hpp"

using namespace sg;

namespace {

struct Requests {  // dispatch_serial handler: every request lands here
  template <class M>
  Status on(const M&, uint16_t) {
    return Status::ok;
  }
};

void check_payload(uint8_t id, const uint8_t* p, size_t n) {
  fuzz::ReencodeCheck re{p, n};
  const Status st = proto::visit_serial(id, p, n, re);
  FUZZ_ASSERT(st == proto::check_serial(id, p, n));
  Requests h;
  const Status ds = proto::dispatch_serial(id, 0, p, n, h);
  FUZZ_ASSERT(ds == st || ds == Status::unknown_message);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  if ((data[0] & 1) == 0) {
    SerialDecoder dec;
    for (size_t i = 1; i < size; ++i) {
      SerialDecoder::Frame f{};
      const Status st = dec.push(data[i], &f);
      if (st == Status::ok) {
        FUZZ_ASSERT(f.len + 8 <= proto::kMaxBody);
        check_payload(f.msg_id, f.payload, f.len);
      }
    }
    return 0;
  }
  if (size < 4) return 0;
  const uint8_t id = data[1];
  const uint16_t seq = static_cast<uint16_t>(data[2] | (data[3] << 8));
  const uint8_t* payload = data + 4;
  const size_t len = size - 4;
  static uint8_t frame[kMaxSerialFrame];
  size_t n = 0;
  const Status st = serial_encode(id, seq, payload, len, frame, sizeof frame, &n);
  if (len > proto::kMaxSerialPayload) {
    FUZZ_ASSERT(st == Status::bad_length);
    return 0;
  }
  FUZZ_ASSERT(st == Status::ok);
  FUZZ_ASSERT(n <= kMaxSerialFrame && frame[n - 1] == 0);
  SerialDecoder dec;
  SerialDecoder::Frame f{};
  for (size_t i = 0; i + 1 < n; ++i) {
    FUZZ_ASSERT(frame[i] != 0);
    FUZZ_ASSERT(dec.push(frame[i], &f) == Status::not_found);
  }
  FUZZ_ASSERT(dec.push(0, &f) == Status::ok);
  FUZZ_ASSERT(f.msg_id == id && f.seq == seq && f.len == len);
  FUZZ_ASSERT(len == 0 || std::memcmp(f.payload, payload, len) == 0);
  check_payload(f.msg_id, f.payload, f.len);
  return 0;
}
