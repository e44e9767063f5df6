// libFuzzer target: a real Module in distributed mode fed authenticated radio
// frames of any body. Owner: distributed mode.
// The input is a sequence of records { kind u8, sender u8, advance_ms u8,
// len u8, body[len] }; the harness seals each body under the network key
// with a fresh counter of that sender (so every frame passes the tag and the
// replay window and reaches the decoders and the law), delivers it, and lets
// advance_ms of time pass with update() every millisecond.
// Invariants: every comparator written is in 0..TOP; while the module runs
// its own law, each leg stays within base +- sum |w| of its rows (clamped to
// 0..TOP): no report can move a leg beyond what the law allows; a module in
// distributed mode always runs rows that carry a table hash.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>

#include "fuzz_common.hpp"
#include "sg/identity.hpp"
#include "sg/module.hpp"
#include "sg/radio_frame.hpp"

using namespace sg;

namespace {

struct Clock0 final : Clock {
  uint64_t t = 1000000;
  uint64_t now_us() const override { return t; }
};
struct Pwm0 final : PwmOutput {
  uint16_t cmp[2] = {};
  Status set_comparator(Side s, uint16_t c) override {
    FUZZ_ASSERT(c <= kTop);
    cmp[static_cast<size_t>(s)] = c;
    return Status::ok;
  }
};
struct Enc0 final : EncoderInput {
  float a = 0.0f;
  Status read_angle(Side, float* out) override {
    a += 0.01f;
    if (a > 6.28f) a = 0.0f;
    *out = a;
    return Status::ok;
  }
};
/// One frame waiting in the inbox at a time.
struct Radio1 final : Radio {
  uint8_t frame[proto::kMaxRadio];
  size_t len = 0;
  bool full = false;
  Status send(const uint8_t*, size_t n) override {
    FUZZ_ASSERT(n <= proto::kMaxRadio);
    return Status::ok;
  }
  Status receive(uint8_t* buf, size_t cap, size_t* n) override {
    if (!full) return Status::not_found;
    full = false;
    if (len > cap) return Status::buffer_too_small;
    std::memcpy(buf, frame, len);
    *n = len;
    return Status::ok;
  }
};

Identity identity() {
  Identity id{};
  id.device_id = 3;
  id.network_id = 0x1234;
  for (size_t i = 0; i < kKeyBytes; ++i) id.key[i] = static_cast<uint8_t>(0x40 + i);
  return id;
}

template <class M>
void deliver_msg(Radio1& radio, Module& mod, const M& m, uint8_t sender, uint32_t counter) {
  proto::RadioHeader h;
  h.version = proto::kRadioVersion;
  h.network_id = identity().network_id;
  h.sender = sender;
  h.epoch = 2;
  h.counter = counter;
  if (radio_seal_msg(h, m, identity().key, radio.frame, sizeof radio.frame, &radio.len) != Status::ok) return;
  radio.full = true;
  mod.poll();
}

/// Each leg within base +- sum |w| of its rows, clamped.
void check_within_law(const Module& mod, const Pwm0& pwm) {
  const ModuleRows& rows = mod.rows();
  for (size_t side = 0; side < 2; ++side) {
    float sum = 0.0f;
    for (size_t e = rows.row_begin[side]; e < rows.row_begin[side + 1]; ++e) sum += std::fabs(rows.weight[e]);
    const float lo = static_cast<float>(rows.base[side]) - sum - 1.0f;
    const float hi = static_cast<float>(rows.base[side]) + sum + 1.0f;
    const float c = static_cast<float>(pwm.cmp[side]);
    FUZZ_ASSERT(c >= (lo < 0.0f ? 0.0f : lo));
    FUZZ_ASSERT(c <= (hi > static_cast<float>(kTop) ? static_cast<float>(kTop) : hi));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Clock0 clock;
  static Pwm0 pwm;
  static Enc0 enc;
  static Radio1 radio;
  static fuzz::MemoryStore store;
  store = fuzz::MemoryStore{};
  clock.t = 1000000;
  FUZZ_ASSERT(save_identity(store, identity()) == Status::ok);
  alignas(Module) static unsigned char room[sizeof(Module)];
  Module* mod = new (room) Module(ModuleConfig{}, clock, pwm, enc, radio, store);
  (void)mod->begin();

  // Into distributed mode with rows of a 4-module table: one edge into each leg.
  uint32_t counter[256] = {};
  proto::RadioControl arm;
  arm.op = proto::RadioOp::arm;
  arm.target = 3;
  deliver_msg(radio, *mod, arm, kCoordinatorId, ++counter[kCoordinatorId]);
  ModuleRows rows;
  rows.table_hash = 0xABCD0001u;
  rows.module = 3;
  rows.modules = 4;
  rows.tick_period_us = 20000;
  rows.base[0] = 1000;
  rows.base[1] = 1000;
  rows.src[0] = 4;
  rows.weight[0] = 400.0f;
  rows.src[1] = 1;
  rows.weight[1] = -250.0f;
  rows.row_begin[1] = 1;
  rows.row_begin[2] = 2;
  proto::RadioRows part;
  rows_part(rows, 0, &part);
  deliver_msg(radio, *mod, part, kCoordinatorId, ++counter[kCoordinatorId]);
  proto::RadioTableSwitch sw;
  sw.op = proto::SwitchOp::commit;
  sw.table_hash = rows.table_hash;
  sw.mode = proto::NetMode::distributed;
  sw.delay_us = 0;
  deliver_msg(radio, *mod, sw, kCoordinatorId, ++counter[kCoordinatorId]);
  clock.t += 1000;
  mod->update();
  FUZZ_ASSERT(mod->state() == ModuleState::distributed);

  size_t pos = 0;
  while (pos + 4 <= size) {
    const uint8_t kind = data[pos];
    const uint8_t sender = data[pos + 1];
    const uint8_t advance_ms = data[pos + 2];
    size_t n = data[pos + 3];
    pos += 4;
    if (n > size - pos) n = size - pos;
    if (n > proto::kMaxRadioBody) n = proto::kMaxRadioBody;
    proto::RadioHeader h;
    h.version = proto::kRadioVersion;
    h.kind = static_cast<proto::RadioKind>(kind % 8);
    h.network_id = identity().network_id;
    h.sender = sender;
    h.epoch = 2;
    h.counter = ++counter[sender];
    if (radio_seal(h, data + pos, n, identity().key, radio.frame, sizeof radio.frame, &radio.len) == Status::ok) {
      radio.full = true;
      mod->poll();
    }
    pos += n;
    for (uint8_t k = 0; k < advance_ms % 64; ++k) {
      clock.t += 1000;
      mod->update();
      if (mod->state() == ModuleState::distributed) check_within_law(*mod, pwm);
    }
    const ModuleRows& now = mod->rows();
    if (mod->state() == ModuleState::distributed) FUZZ_ASSERT(now.table_hash != 0);
  }
  mod->~Module();
  return 0;
}
