// The scheduler driving the real World (through WorldTarget) over an
// in-memory serial link: a sim_step request runs exactly its ticks and is
// acked; a scheduled fault reaches the world; realtime follows a fake clock.
#include <doctest/doctest.h>

#include <cstring>
#include <vector>

#include "sg/proto/messages.hpp"
#include "sg/serial_frame.hpp"
#include "sg/sim/scheduler.hpp"
#include "sg/sim/world.hpp"

using namespace sg::sim;

namespace {

class MemoryLink final : public sg::SerialLink {
 public:
  size_t read(uint8_t* buf, size_t cap) override {
    const size_t n = std::min(cap, in.size() - pos);
    if (n == 0) return 0;
    std::memcpy(buf, in.data() + pos, n);
    pos += n;
    return n;
  }
  sg::Status write(const uint8_t* data, size_t len) override {
    out.insert(out.end(), data, data + len);
    return sg::Status::ok;
  }
  template <class M>
  void send(const M& m, uint16_t seq) {
    uint8_t frame[sg::kMaxSerialFrame];
    size_t len = 0;
    REQUIRE(sg::serial_encode_msg(m, seq, frame, sizeof frame, &len) == sg::Status::ok);
    in.insert(in.end(), frame, frame + len);
  }
  // The frames written so far, as (msg id, seq).
  std::vector<std::pair<uint8_t, uint16_t>> frames() const {
    std::vector<std::pair<uint8_t, uint16_t>> got;
    sg::SerialDecoder dec;
    for (const uint8_t b : out) {
      sg::SerialDecoder::Frame f{};
      if (dec.push(b, &f) == sg::Status::ok) got.emplace_back(f.msg_id, f.seq);
    }
    return got;
  }
  std::vector<uint8_t> in, out;
  size_t pos = 0;
};

class FakeClock final : public WallClock {
 public:
  uint64_t now_us() override { return t_us; }
  uint64_t t_us = 0;
};

class MemoryPort final : public HostPort {
 public:
  MemoryPort(MemoryLink& l, FakeClock& c) : link(l), clock(c) {}
  bool connected() const override { return true; }
  bool input_ended() const override { return false; }
  bool output_failed() const override { return false; }
  bool has_request() const override {
    return link.pos < link.in.size() && std::memchr(link.in.data() + link.pos, 0, link.in.size() - link.pos) != nullptr;
  }
  bool output_congested() const override { return false; }
  void service(int timeout_ms) override { clock.t_us += static_cast<uint64_t>(timeout_ms) * 1000u; }
  void drop_client() override {}
  bool accepts_new_clients() const override { return false; }
  MemoryLink& link;
  FakeClock& clock;
};

WorldOptions small_world(bool lockstep) {
  WorldOptions o;
  o.modules = 2;
  o.plant = PlantKind::ideal;
  o.radio.ideal = true;
  o.lockstep = lockstep;
  return o;
}

}  // namespace

TEST_CASE("lockstep on the real world: a sim_step runs its ticks, then is acked, and a fault lands at its tick") {
  MemoryLink link;
  World world(small_world(true), link, nullptr);
  REQUIRE(world.begin() == sg::Status::ok);
  WorldTarget target(world);
  FakeClock clock;
  MemoryPort port(link, clock);
  Scheduler s(target, port, clock, true,
              {{3, sg::proto::Fault::cut_link, 1, 0}, {1, sg::proto::Fault::cut_link, 9, 0}});
  s.start();
  auto run_ticks = [&](uint32_t n, uint16_t seq) {
    sg::proto::SimStep step;
    step.ticks = n;
    link.send(step, seq);
    const uint64_t until = world.ticks_run() + n;
    for (int i = 0; i < 100000 && world.ticks_run() < until; ++i) (void)s.step();
    for (int i = 0; i < 10; ++i) (void)s.step();
    bool acked = false;
    for (const auto& f : link.frames()) acked = acked || (f.first == sg::proto::Ack::kId && f.second == seq);
    CHECK(acked);
  };
  run_ticks(2, 41);
  CHECK(world.ticks_run() == 2);
  CHECK_FALSE(world.radio().cut(1));  // its tick has not come yet
  run_ticks(4, 42);
  CHECK(world.ticks_run() == 6);
  CHECK(world.radio().cut(1));
  CHECK(s.faults_run() == 1);
  CHECK(s.faults_refused() == 1);  // module 9 of 2
  const uint64_t now = world.now_us();
  for (int i = 0; i < 50; ++i) (void)s.step();
  CHECK(world.now_us() == now);  // no request, no time
}

TEST_CASE("realtime on the real world follows the fake clock") {
  MemoryLink link;
  World world(small_world(false), link, nullptr);
  REQUIRE(world.begin() == sg::Status::ok);
  WorldTarget target(world);
  FakeClock clock;
  MemoryPort port(link, clock);
  Scheduler s(target, port, clock, false, {});
  s.start();
  const uint64_t world0 = world.now_us();
  for (int i = 0; i < 100; ++i) {
    clock.t_us += 3000;
    (void)s.step();
  }
  const uint64_t wall = clock.t_us;
  CHECK(world.now_us() - world0 <= wall + world.options().physics_step_us);
  CHECK(world.now_us() - world0 + 5000 >= wall);
  CHECK(world.ticks_run() >= wall / world.options().tick_us - 1);
}
