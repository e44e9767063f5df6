// A freestanding rv32imac program that runs the real coordinator and real
// modules on an in-memory radio and serial link, the way the emulator does,
// and brackets the parts the chip does every tick with marker calls:
//   marker pair 0: Coordinator::tick() (track modules, sin/cos, the law,
//                  order parameters, sealing the command frames, telemetry;
//                  the edge learner is not running)
//   marker pair 1: Module::poll() of module 0 on the frames of that tick
//                  (opening and checking each command frame, writing its
//                  comparators)
// The instruction counter (insn_count_plugin.c) counts only between markers,
// so the set-up (table upload over the serial protocol, arming the modules)
// costs nothing in the figures.
//
// Usage (under qemu-riscv32): tick_program paper|64x6|max
//   paper: 9 modules, complete left and right subgraphs plus six signed
//          L<m>-R<m> links in both directions (156 edges, the paper's robot)
//   64x6:  64 modules, 6-regular left and right subgraphs (768 edges); a
//          circulant graph (neighbours m±1, m±2, m±3), since the cost of an
//          edge does not depend on which nodes it joins
//   max:   64 modules (128 nodes), complete subgraphs plus 128 L<m>-R<m>
//          edges: the largest table, 8192 edges
// Exit status 0 when every check passed; otherwise a code naming the check
// (see Check below), so a broken set-up cannot pass for a cheap tick.
#include <stddef.h>
#include <stdint.h>

#include <cstring>

#include "sg/coordinator.hpp"
#include "sg/crc32c.hpp"
#include "sg/identity.hpp"
#include "sg/module.hpp"
#include "sg/serial_frame.hpp"

// No <new> here: the one placement form the program uses.
inline void* operator new(size_t, void* where) noexcept { return where; }

extern "C" {
[[noreturn]] void sg_rt_exit(int code);
void sg_mark_begin_0();
void sg_mark_end_0();
void sg_mark_begin_1();
void sg_mark_end_1();
}

namespace {

namespace proto = sg::proto;
using sg::Status;

enum class Check : int {
  ok = 0,
  bad_arguments = 2,
  table_not_built = 3,
  request_refused = 4,
  table_not_running = 5,
  module_not_armed = 6,
  module_missing = 7,
  comparator_not_applied = 8,
  no_command_frames = 9,
};

[[noreturn]] void fail(Check c) { sg_rt_exit(static_cast<int>(c)); }
void require(bool ok, Check c) {
  if (!ok) fail(c);
}

constexpr size_t kModulesMax = 64;
constexpr uint32_t kStepUs = 1000;

// ---- fake hardware, fixed capacities, no heap. Every function of a class
// whose name starts with Bench is left out of the counts (bench_rv32.py
// excludes them by name): copying frames between fake radios is not work
// the chip does. What stays in is the core's call into the interface.

class BenchClock : public sg::Clock {
 public:
  uint64_t t = 1000000;
  uint64_t now_us() const override { return t; }
};

class BenchPwm : public sg::PwmOutput {
 public:
  uint16_t cmp[2] = {};
  Status set_comparator(sg::Side side, uint16_t value) override {
    if (value > sg::kTop) return Status::bad_field;
    cmp[static_cast<size_t>(side)] = value;
    return Status::ok;
  }
};

// Each leg turns at its own constant rate from its own start angle, in
// ANGLE_COUNTS (65536 per turn) so the program needs no maths library.
class BenchEncoder : public sg::EncoderInput {
 public:
  const BenchClock* clock = nullptr;
  uint32_t start_counts[2] = {};
  uint32_t counts_per_ms[2] = {};
  Status read_angle(sg::Side side, float* angle_rad) override {
    const size_t s = static_cast<size_t>(side);
    const uint32_t ms = static_cast<uint32_t>(clock->t / 1000);
    const uint32_t c = (start_counts[s] + ms * counts_per_ms[s]) & 0xFFFFu;
    *angle_rad = static_cast<float>(c) * (6.2831853f / 65536.0f);
    return Status::ok;
  }
};

class BenchStore : public sg::Store {
 public:
  Status load(sg::StoreKey key, uint8_t* buf, size_t cap, size_t* len) override {
    const Slot& s = slot_[static_cast<size_t>(key) % kKeys];
    if (!s.present) return Status::not_found;
    if (s.len > cap) return Status::buffer_too_small;
    for (size_t i = 0; i < s.len; ++i) buf[i] = s.bytes[i];
    *len = s.len;
    return Status::ok;
  }
  Status save(sg::StoreKey key, const uint8_t* data, size_t len) override {
    if (len > sg::kMaxStoreRecordBytes) return Status::store_error;
    Slot& s = slot_[static_cast<size_t>(key) % kKeys];
    for (size_t i = 0; i < len; ++i) s.bytes[i] = data[i];
    s.len = len;
    s.present = true;
    return Status::ok;
  }

 private:
  static constexpr size_t kKeys = 8;
  struct Slot {
    bool present = false;
    size_t len = 0;
    uint8_t bytes[sg::kMaxStoreRecordBytes] = {};
  };
  Slot slot_[kKeys];
};

// Host side of the serial link: requests are placed in `in`; what the
// coordinator writes (replies, telemetry) is only counted, except that the
// last reply's message id is kept to see whether a request was refused.
class BenchSerial : public sg::SerialLink {
 public:
  uint8_t in[sg::kMaxSerialFrame] = {};
  size_t in_len = 0;
  size_t in_pos = 0;
  uint32_t bytes_out = 0;
  size_t read(uint8_t* buf, size_t cap) override {
    size_t n = 0;
    while (n < cap && in_pos < in_len) buf[n++] = in[in_pos++];
    return n;
  }
  Status write(const uint8_t* data, size_t len) override {
    (void)data;
    bytes_out += static_cast<uint32_t>(len);
    return Status::ok;
  }
};

struct BenchFrame {
  size_t len = 0;
  uint8_t bytes[proto::kMaxRadio] = {};
};

// A FIFO of radio frames; full means the frame is lost (as on air).
class BenchFrameQueue {
 public:
  BenchFrameQueue(BenchFrame* slots, size_t depth) : slots_(slots), depth_(depth) {}
  void push(const uint8_t* f, size_t len) {
    if (count_ == depth_ || len > proto::kMaxRadio) return;
    BenchFrame& d = slots_[(head_ + count_) % depth_];
    for (size_t i = 0; i < len; ++i) d.bytes[i] = f[i];
    d.len = len;
    ++count_;
  }
  Status pop(uint8_t* buf, size_t cap, size_t* len) {
    if (count_ == 0) return Status::not_found;
    const BenchFrame& s = slots_[head_];
    head_ = (head_ + 1) % depth_;
    --count_;
    if (s.len > cap) return Status::buffer_too_small;
    for (size_t i = 0; i < s.len; ++i) buf[i] = s.bytes[i];
    *len = s.len;
    return Status::ok;
  }

 private:
  BenchFrame* slots_;
  size_t depth_;
  size_t head_ = 0;
  size_t count_ = 0;
};

class BenchBus;

// One radio endpoint. The coordinator's frames reach every module; a
// module's reports reach only the coordinator: on air the other modules
// would hear them too, but they drop them after checking the tag, which is
// no part of the tick measured here.
class BenchRadio : public sg::Radio {
 public:
  BenchRadio(BenchBus* bus, bool is_coordinator, BenchFrame* slots, size_t depth)
      : bus_(bus), coordinator_(is_coordinator), inbox_(slots, depth) {}
  Status send(const uint8_t* frame, size_t len) override;
  Status receive(uint8_t* buf, size_t cap, size_t* len) override { return inbox_.pop(buf, cap, len); }
  void deliver(const uint8_t* frame, size_t len) { inbox_.push(frame, len); }
  uint32_t sent = 0;

 private:
  BenchBus* bus_;
  bool coordinator_;
  BenchFrameQueue inbox_;
};

class BenchBus {
 public:
  BenchRadio* coordinator = nullptr;
  BenchRadio* modules[kModulesMax] = {};
  size_t n_modules = 0;
  void from(bool is_coordinator, const uint8_t* frame, size_t len) {
    if (!is_coordinator) {
      coordinator->deliver(frame, len);
      return;
    }
    for (size_t m = 0; m < n_modules; ++m) modules[m]->deliver(frame, len);
  }
};

Status BenchRadio::send(const uint8_t* frame, size_t len) {
  ++sent;
  bus_->from(coordinator_, frame, len);
  return Status::ok;
}

sg::Identity identity_of(uint8_t device_id) {
  sg::Identity id;
  id.device_id = device_id;
  id.network_id = 0x5A17;
  for (size_t i = 0; i < sg::kKeyBytes; ++i) id.key[i] = static_cast<uint8_t>(0x31 + 7 * i);
  return id;
}

// ---- the graph-table blob, byte by byte from the schema's layout

class BlobWriter {
 public:
  uint8_t bytes[sg::kMaxTableBlob] = {};
  size_t len = 0;
  void u8(uint8_t v) { bytes[len++] = v; }
  void u16(uint16_t v) {
    u8(static_cast<uint8_t>(v));
    u8(static_cast<uint8_t>(v >> 8));
  }
  void u32(uint32_t v) {
    u16(static_cast<uint16_t>(v));
    u16(static_cast<uint16_t>(v >> 16));
  }
  void edge(size_t src, size_t dst, float w) {
    u8(static_cast<uint8_t>(src));
    u8(static_cast<uint8_t>(dst));
    uint32_t bits = 0;
    std::memcpy(&bits, &w, sizeof bits);
    u32(bits);
  }
  void header(size_t modules, size_t edges) {
    u8(1);  // table format
    u8(static_cast<uint8_t>(modules));
    u16(0);
    u32(0);  // tick period: the coordinator's default (75 ms)
    u16(static_cast<uint16_t>(edges));
    for (size_t i = 0; i < 2 * modules; ++i) u16(1000);
  }
};

constexpr size_t node(size_t module, size_t side) { return 2 * module + side; }

// Every node of a side pulls every other node of that side with k / N.
void complete_sides(BlobWriter& b, size_t modules, float k) {
  const float w = k / static_cast<float>(modules);
  for (size_t side = 0; side < 2; ++side)
    for (size_t dst = 0; dst < modules; ++dst)
      for (size_t src = 0; src < modules; ++src)
        if (src != dst) b.edge(node(src, side), node(dst, side), w);
}

size_t build_table(BlobWriter& b, const char* size) {
  auto is = [size](const char* s) {
    size_t i = 0;
    for (; s[i] != 0 && size[i] == s[i]; ++i) {
    }
    return s[i] == 0 && size[i] == 0;
  };
  if (is("paper")) {
    b.header(9, 9 * 8 * 2 + 12);
    complete_sides(b, 9, 300.0f);
    for (size_t m = 0; m < 6; ++m) {  // six negative inter links, both directions
      b.edge(node(m, 0), node(m, 1), -450.0f);
      b.edge(node(m, 1), node(m, 0), -450.0f);
    }
    return 9;
  }
  if (is("64x6")) {
    b.header(64, 64 * 6 * 2);
    const float w = 300.0f / 64.0f;
    for (size_t side = 0; side < 2; ++side)
      for (size_t dst = 0; dst < 64; ++dst)
        for (size_t hop = 1; hop <= 3; ++hop) {
          b.edge(node((dst + hop) % 64, side), node(dst, side), w);
          b.edge(node((dst + 64 - hop) % 64, side), node(dst, side), w);
        }
    return 64;
  }
  if (is("max")) {
    b.header(64, sg::kMaxEdges);
    complete_sides(b, 64, 300.0f);
    for (size_t m = 0; m < 64; ++m) {
      b.edge(node(m, 0), node(m, 1), 7.0f);
      b.edge(node(m, 1), node(m, 0), 7.0f);
    }
    return 64;
  }
  fail(Check::bad_arguments);
}

// ---- the world: one coordinator, n modules, stepped in 1 ms like the emulator

struct ModuleRig {
  BenchPwm pwm;
  BenchEncoder encoder;
  BenchStore store;
  BenchFrame inbox[64];
  alignas(BenchRadio) uint8_t radio_bytes[sizeof(BenchRadio)];
  alignas(sg::Module) uint8_t module_bytes[sizeof(sg::Module)];
  BenchRadio* radio = nullptr;
  sg::Module* module = nullptr;
};

struct World {
  BenchClock clock;
  BenchSerial serial;
  BenchStore store;
  BenchBus bus;
  BenchFrame inbox[4 * kModulesMax];
  alignas(BenchRadio) uint8_t radio_bytes[sizeof(BenchRadio)];
  alignas(sg::Coordinator) uint8_t coordinator_bytes[sizeof(sg::Coordinator)];
  BenchRadio* radio = nullptr;
  sg::Coordinator* coordinator = nullptr;
  ModuleRig rigs[kModulesMax];
  size_t n_modules = 0;
  uint16_t seq = 1;
  bool tick_just_ran = false;  ///< module 0's next poll takes that tick's frames
  BlobWriter blob;
  proto::TableChunk chunk;  // ~1 KB: kept off the stack
};

alignas(16) uint8_t g_world_bytes[sizeof(World)];

template <class M>
void request(World& w, const M& m) {
  size_t len = 0;
  require(sg::serial_encode_msg(m, w.seq++, w.serial.in, sizeof w.serial.in, &len) == Status::ok,
          Check::request_refused);
  w.serial.in_len = len;
  w.serial.in_pos = 0;
  w.coordinator->poll();
  require(w.serial.in_pos == w.serial.in_len, Check::request_refused);
}

void upload_table(World& w) {
  const uint32_t hash = sg::crc32c(w.blob.bytes, w.blob.len);
  proto::TableBegin begin;
  begin.total_len = static_cast<uint32_t>(w.blob.len);
  begin.hash = hash;
  request(w, begin);
  proto::TableChunk& chunk = w.chunk;
  for (size_t off = 0; off < w.blob.len; off += 1000) {
    const size_t n = w.blob.len - off < 1000 ? w.blob.len - off : 1000;
    chunk.offset = static_cast<uint32_t>(off);
    chunk.data.size = static_cast<uint16_t>(n);
    for (size_t i = 0; i < n; ++i) chunk.data.data[i] = w.blob.bytes[off + i];
    request(w, chunk);
  }
  proto::TableCommit commit;
  commit.hash = hash;
  request(w, commit);
  require(w.coordinator->table_pending(), Check::table_not_built);
  proto::RunControl run;
  run.op = proto::RunOp::start;
  request(w, run);
}

void setup(World& w, const char* size) {
  w.n_modules = build_table(w.blob, size);
  require(sg::save_identity(w.store, identity_of(0)) == Status::ok, Check::table_not_built);
  w.radio = new (w.radio_bytes) BenchRadio(&w.bus, true, w.inbox, sizeof w.inbox / sizeof w.inbox[0]);
  w.bus.coordinator = w.radio;
  sg::CoordinatorConfig cfg;
  w.coordinator = new (w.coordinator_bytes) sg::Coordinator(cfg, w.clock, *w.radio, w.serial, w.store);
  require(w.coordinator->begin() == Status::ok, Check::table_not_built);
  for (size_t m = 0; m < w.n_modules; ++m) {
    ModuleRig& r = w.rigs[m];
    require(sg::save_identity(r.store, identity_of(static_cast<uint8_t>(m))) == Status::ok, Check::table_not_built);
    r.encoder.clock = &w.clock;
    r.encoder.start_counts[0] = static_cast<uint32_t>(m * 7919u) & 0xFFFFu;
    r.encoder.start_counts[1] = static_cast<uint32_t>(m * 7919u + 32768u) & 0xFFFFu;
    r.encoder.counts_per_ms[0] = 90 + static_cast<uint32_t>(m % 5);
    r.encoder.counts_per_ms[1] = 92 + static_cast<uint32_t>(m % 3);
    r.radio = new (r.radio_bytes) BenchRadio(&w.bus, false, r.inbox, sizeof r.inbox / sizeof r.inbox[0]);
    w.bus.modules[m] = r.radio;
    sg::ModuleConfig mc;
    r.module = new (r.module_bytes) sg::Module(mc, w.clock, r.pwm, r.encoder, *r.radio, r.store);
    require(r.module->begin() == Status::ok, Check::table_not_built);
  }
  w.bus.n_modules = w.n_modules;
  upload_table(w);
}

// One 1 ms step. measure: bracket the tick (if one is due) and, in the step
// after a tick, module 0's poll.

void step(World& w, bool measure) {
  w.clock.t += kStepUs;
  for (size_t m = 0; m < w.n_modules; ++m) {
    sg::Module& mod = *w.rigs[m].module;
    if (measure && m == 0 && w.tick_just_ran) {
      sg_mark_begin_1();
      mod.poll();
      sg_mark_end_1();
    } else {
      mod.poll();
    }
    mod.update();
  }
  w.tick_just_ran = false;
  w.coordinator->poll();
  if (w.clock.t >= w.coordinator->next_tick_us()) {
    if (measure) {
      sg_mark_begin_0();
      w.coordinator->tick();
      sg_mark_end_0();
      w.tick_just_ran = true;
    } else {
      w.coordinator->tick();
    }
  }
}

void check_steady(World& w) {
  require(w.coordinator->running(), Check::table_not_running);
  require(w.coordinator->node_count() == 2 * w.n_modules, Check::table_not_running);
  require(w.coordinator->table().edges() == (w.blob.len - sg::kTableHeaderBytes - 4 * w.n_modules) / sg::kTableEdgeBytes,
          Check::table_not_running);
  for (size_t m = 0; m < w.n_modules; ++m) {
    require(w.rigs[m].module->armed(), Check::module_not_armed);
    for (size_t side = 0; side < 2; ++side)
      require((w.coordinator->node_flags(node(m, side)) & proto::NodeFlag::missing) == 0, Check::module_missing);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) fail(Check::bad_arguments);
  World& w = *new (g_world_bytes) World();
  setup(w, argv[1]);
  constexpr uint32_t kWarmupMs = 1500; // arm, first reports, every module tracked
  constexpr int kMeasuredTicks = 8;
  for (uint32_t t = 0; t < kWarmupMs; ++t) step(w, false);
  check_steady(w);
  const uint32_t sent_before = w.radio->sent;
  const uint32_t ticks_before = w.coordinator->tick_index();
  while (w.coordinator->tick_index() - ticks_before < static_cast<uint32_t>(kMeasuredTicks)) step(w, true);
  step(w, true);  // module 0 takes the last tick's frames
  check_steady(w);
  require(w.radio->sent > sent_before, Check::no_command_frames);
  const BenchPwm& pwm = w.rigs[0].pwm;
  require(pwm.cmp[0] == w.coordinator->comparator(0) && pwm.cmp[1] == w.coordinator->comparator(1),
          Check::comparator_not_applied);
  return static_cast<int>(Check::ok);
}
