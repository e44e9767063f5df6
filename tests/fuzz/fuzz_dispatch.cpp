// libFuzzer target: the serial message dispatcher of a real Coordinator and
// of a real Module (provisioning), stateful. Owner: reliability.
// The input is a sequence of records { msg_id u8, len u8, payload[len] }
// (a msg_id of 0xFF means "run one control tick" instead); the harness frames
// each record itself (valid COBS and CRC-32C) so every one reaches dispatch.
// Invariants: every request gets exactly one reply with its seq (the sim
// hooks are absent, so sim_step is refused too; an id that is not a request
// gets a nack), every reply decodes, the
// comparators never leave 0..TOP, and the key never appears in any output.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>

#include "fuzz_common.hpp"
#include "sg/coordinator.hpp"
#include "sg/module.hpp"

using namespace sg;

namespace {

struct Clock0 final : Clock {
  uint64_t t = 1000000;
  uint64_t now_us() const override { return t; }
};
struct Radio0 final : Radio {
  size_t sent = 0;
  Status send(const uint8_t*, size_t len) override {
    FUZZ_ASSERT(len <= proto::kMaxRadio);
    ++sent;
    return Status::ok;
  }
  Status receive(uint8_t*, size_t, size_t*) override { return Status::not_found; }
};
struct Pwm0 final : PwmOutput {
  Status set_comparator(Side, uint16_t cmp) override {
    FUZZ_ASSERT(cmp <= kTop);
    return Status::ok;
  }
};
struct Enc0 final : EncoderInput {
  Status read_angle(Side, float* a) override {
    *a = 1.0f;
    return Status::ok;
  }
};
/// Serial link: input queued by the harness, output checked frame by frame.
struct Link final : SerialLink {
  uint8_t in[4096];
  size_t in_len = 0, in_pos = 0;
  SerialDecoder dec;
  size_t replies_for_seq = 0;
  uint16_t want_seq = 0;
  bool input_has_key_half = false;
  size_t read(uint8_t* buf, size_t cap) override {
    size_t n = in_len - in_pos < cap ? in_len - in_pos : cap;
    std::memcpy(buf, in + in_pos, n);
    in_pos += n;
    return n;
  }
  Status write(const uint8_t* d, size_t n) override {
    for (size_t i = 0; i < n; ++i) {
      SerialDecoder::Frame f{};
      const Status st = dec.push(d[i], &f);
      FUZZ_ASSERT(st == Status::ok || st == Status::not_found);  // a device never writes a broken frame
      if (st != Status::ok) continue;
      FUZZ_ASSERT(proto::check_serial(f.msg_id, f.payload, f.len) == Status::ok);
      const bool event = f.msg_id == proto::Telemetry::kId || f.msg_id == proto::LearnerEvent::kId || f.msg_id == proto::Log::kId;
      if (!event && f.seq == want_seq) ++replies_for_seq;
      // Requests can echo their own bytes back (table read-back, calibration
      // read-back), so key-like bytes only count as a leak when the input did
      // not carry them itself.
      if (!input_has_key_half) {
        for (size_t k = 0; k + 8 <= f.len; ++k) FUZZ_ASSERT(std::memcmp(f.payload + k, kKeyHalf, 8) != 0);
      }
    }
    return Status::ok;
  }
  static constexpr uint8_t kKeyHalf[8] = {0xA0, 0xA1, 0xA2, 0xA3, 0xA4, 0xA5, 0xA6, 0xA7};
};

void feed(Link& link, uint8_t msg_id, uint16_t seq, const uint8_t* p, size_t n) {
  static uint8_t frame[kMaxSerialFrame];
  size_t len = 0;
  FUZZ_ASSERT(serial_encode(msg_id, seq, p, n, frame, sizeof frame, &len) == Status::ok);
  link.in_len = link.in_pos = 0;
  std::memcpy(link.in, frame, len);
  link.in_len = len;
  link.want_seq = seq;
  link.replies_for_seq = 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Clock0 clock;
  static Radio0 radio;
  static Pwm0 pwm;
  static Enc0 enc;
  static Link link, mlink;
  // Fresh devices per input (stores too), so that every input is reproducible alone.
  static fuzz::MemoryStore store, mstore;
  store = fuzz::MemoryStore{};
  mstore = fuzz::MemoryStore{};
  Identity id;
  id.device_id = 0;
  id.network_id = 7;
  for (size_t i = 0; i < 16; ++i) id.key[i] = static_cast<uint8_t>(0xA0 + i);
  FUZZ_ASSERT(save_identity(store, id) == Status::ok);
  FUZZ_ASSERT(save_identity(mstore, id) == Status::ok);
  static Coordinator* coord = nullptr;
  static Module* mod = nullptr;
  alignas(Coordinator) static uint8_t cbuf[sizeof(Coordinator)];
  alignas(Module) static uint8_t mbuf[sizeof(Module)];
  if (coord != nullptr) coord->~Coordinator();
  if (mod != nullptr) mod->~Module();
  coord = new (cbuf) Coordinator(CoordinatorConfig{}, clock, radio, link, store);
  mod = new (mbuf) Module(ModuleConfig{}, clock, pwm, enc, radio, mstore);
  (void)coord->begin();
  (void)mod->begin();
  bool has_key = false;
  for (size_t k = 0; k + 8 <= size && !has_key; ++k) has_key = std::memcmp(data + k, Link::kKeyHalf, 8) == 0;
  link.input_has_key_half = mlink.input_has_key_half = has_key;
  uint16_t seq = 1;
  size_t i = 0;
  while (i + 2 <= size) {
    const uint8_t msg_id = data[i];
    size_t n = data[i + 1];
    i += 2;
    if (n > size - i) n = size - i;
    if (msg_id == 0xFF) {
      clock.t += 75000;
      coord->tick();
      for (size_t k = 0; k < kMaxNodes; ++k) FUZZ_ASSERT(coord->comparator(k) <= kTop);
      mod->update();
      continue;
    }
    feed(link, msg_id, seq, data + i, n);
    coord->poll();
    FUZZ_ASSERT(link.replies_for_seq == 1);  // a request, an unknown id or a device-to-host id: one reply each
    feed(mlink, msg_id, seq, data + i, n);
    mod->on_serial(mlink);
    FUZZ_ASSERT(mlink.replies_for_seq == 1);
    i += n;
    ++seq;
  }
  return 0;
}
