// Distributed mode in the core: a module's rows give the centralized law's
// comparators bit for bit; staging refuses every broken part and never
// touches the rows in use; the neighbour table extrapolates with the clock
// offset and velocity and stops at the stale time; a module in distributed
// mode is moved by a neighbour's valid report only, and not by a forged,
// replayed or impossible one, and a silent neighbour stops pulling.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "sg/fast_math.hpp"
#include "sg/graph_table.hpp"
#include "sg/law.hpp"
#include "sg/module.hpp"
#include "sg/module_rows.hpp"
#include "sg/neighbour_table.hpp"
#include "table_builder.hpp"
#include "test_kit.hpp"

using namespace sgtest;
namespace proto = sg::proto;
using sg::Status;

namespace {

/// A random valid table: each possible edge present with probability p.
Bytes random_table(std::mt19937& rng, uint8_t modules, double p) {
  std::uniform_real_distribution<float> w(-400.0f, 400.0f);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> base(0, 2000);
  std::vector<uint16_t> bases;
  for (size_t i = 0; i < 2u * modules; ++i) bases.push_back(static_cast<uint16_t>(base(rng)));
  std::vector<TestEdge> edges;
  for (size_t d = 0; d < 2u * modules; ++d) {
    for (size_t s = 0; s < 2u * modules; ++s) {
      if (s != d && u(rng) < p) edges.push_back({static_cast<uint8_t>(s), static_cast<uint8_t>(d), w(rng)});
    }
  }
  std::shuffle(edges.begin(), edges.end(), rng);  // blob order is not destination order
  return make_table(modules, 0, bases, edges);
}

struct Compiled {
  sg::TableBlob blob;
  sg::GraphTable table;
};

std::unique_ptr<Compiled> compile(const Bytes& bytes) {
  auto c = std::make_unique<Compiled>();
  auto seen = std::make_unique<sg::EdgeSeen>();
  sg::TableError err;
  REQUIRE(sg::validate_table(bytes.data(), bytes.size(), seen.get(), &c->blob.info, &err) == Status::ok);
  std::copy(bytes.begin(), bytes.end(), c->blob.bytes);
  c->blob.len = bytes.size();
  c->table.compile(c->blob.bytes, c->blob.len, c->blob.info);
  return c;
}

/// Stages every part of the rows; the staging's rows.
sg::ModuleRows stage_all(const sg::ModuleRows& rows) {
  sg::RowsStage st;
  for (size_t k = 0; k < sg::rows_parts(rows); ++k) {
    proto::RadioRows part;
    sg::rows_part(rows, k, &part);
    REQUIRE(st.take(part, rows.module) == Status::ok);
  }
  REQUIRE(st.complete());
  return st.rows();
}

}  // namespace

TEST_CASE("every module's rows, cut from the blob and carried in parts, give the centralized law's comparators bit for bit") {
  std::mt19937 rng(7);
  // 33 modules complete and 64 at 45 % stay within MAX_EDGES (8192).
  for (uint8_t modules : {uint8_t{1}, uint8_t{2}, uint8_t{9}, uint8_t{33}, uint8_t{64}}) {
    for (double p : {0.05, 0.45, 1.0}) {
      if (modules == 64 && p == 1.0) continue;
      CAPTURE(static_cast<int>(modules));
      CAPTURE(p);
      const auto c = compile(random_table(rng, modules, p));
      auto phase = std::make_unique<sg::PhaseVectors>();
      std::uniform_int_distribution<int> angle(0, 65535);
      for (size_t i = 0; i < sg::kMaxNodes; ++i) {
        const sg::SinCos sc = sg::sincos_counts(static_cast<uint16_t>(angle(rng)));
        phase->sin_v[i] = sc.s;
        phase->cos_v[i] = sc.c;
      }
      uint16_t central[sg::kMaxNodes] = {};
      sg::compute_law(c->table, *phase, nullptr, 0, nullptr, central);
      size_t multi_part = 0;
      for (size_t m = 0; m < modules; ++m) {
        sg::ModuleRows rows;
        sg::rows_of(c->blob, m, 75000, &rows);
        if (sg::rows_parts(rows) > 1) ++multi_part;
        const sg::ModuleRows got = stage_all(rows);
        CHECK(got.table_hash == c->table.hash());
        uint16_t own[2];
        sg::compute_rows(got, *phase, own);
        CHECK(own[0] == central[2 * m]);
        CHECK(own[1] == central[2 * m + 1]);
      }
      if (modules == 33 && p == 1.0) CHECK(multi_part == modules);  // 130 edges: 4 parts each
    }
  }
}

TEST_CASE("staging refuses every broken part, drops what it had, and a bad part is never half applied") {
  std::mt19937 rng(11);
  const auto c = compile(random_table(rng, 9, 1.0));
  sg::ModuleRows rows;
  sg::rows_of(c->blob, 4, 75000, &rows);
  REQUIRE(sg::rows_parts(rows) == 1);
  proto::RadioRows good;
  sg::rows_part(rows, 0, &good);

  struct Breakage {
    const char* what;
    Status want;
    void (*apply)(proto::RadioRows*);
  };
  const Breakage cases[] = {
      {"another target", Status::bad_field, [](proto::RadioRows* r) { r->target = 5; }},
      {"a base above TOP", Status::bad_field, [](proto::RadioRows* r) { r->base_left = 2001; }},
      {"a tick period out of range", Status::bad_field, [](proto::RadioRows* r) { r->tick_period_us = 1000; }},
      {"more edges than announced", Status::bad_length, [](proto::RadioRows* r) { r->edge_total = 3; }},
      {"a source outside the table", Status::table_bad_node, [](proto::RadioRows* r) { r->src.data[0] = 18; }},
      {"a self loop", Status::table_bad_node, [](proto::RadioRows* r) { r->src.data[0] = 8; }},
      {"a weight that is not finite", Status::table_bad_weight,
       [](proto::RadioRows* r) { r->weight.data[2] = std::nanf(""); }},
      {"a weight above MAX_ABS_WEIGHT", Status::table_bad_weight, [](proto::RadioRows* r) { r->weight.data[1] = 1e6f; }},
      {"a left edge after a right one", Status::bad_field,
       [](proto::RadioRows* r) { r->src.data[r->src.size - 1] &= static_cast<uint8_t>(~sg::kRowsRightBit); }},
      {"a CRC that does not match", Status::table_hash_mismatch, [](proto::RadioRows* r) { r->rows_crc ^= 1u; }},
      {"a changed weight under the same CRC", Status::table_hash_mismatch,
       [](proto::RadioRows* r) { r->weight.data[0] += 1.0f; }},
  };
  for (const Breakage& b : cases) {
    CAPTURE(b.what);
    sg::RowsStage st;
    proto::RadioRows bad = good;
    b.apply(&bad);
    CHECK(st.take(bad, 4) == b.want);
    CHECK_FALSE(st.complete());
    CHECK(st.staged_hash() == 0);
    // A good staging is dropped by a broken part of it too (the newest wins, whole or not at all).
    REQUIRE(st.take(good, 4) == Status::ok);
    REQUIRE(st.complete());
    bad.part = 0;
    CHECK(st.take(bad, 4) == b.want);
    CHECK_FALSE(st.complete());
  }
}

TEST_CASE("parts out of order wait for the next round; a part of another table starts again") {
  std::mt19937 rng(3);
  const auto c = compile(random_table(rng, 33, 1.0));
  sg::ModuleRows rows;
  sg::rows_of(c->blob, 10, 75000, &rows);
  const size_t parts = sg::rows_parts(rows);
  REQUIRE(parts > 2);
  sg::RowsStage st;
  proto::RadioRows p0, p1, p2;
  sg::rows_part(rows, 0, &p0);
  sg::rows_part(rows, 1, &p1);
  sg::rows_part(rows, 2, &p2);
  CHECK(st.take(p1, 10) == Status::table_bad_offset);  // joined mid-way
  CHECK(st.take(p0, 10) == Status::ok);
  CHECK(st.take(p2, 10) == Status::table_bad_offset);  // part 1 lost
  CHECK(st.take(p1, 10) == Status::ok);
  for (size_t k = 2; k < parts; ++k) {
    proto::RadioRows p;
    sg::rows_part(rows, k, &p);
    CHECK(st.take(p, 10) == Status::ok);
  }
  CHECK(st.complete());
  CHECK(st.staged_hash() == rows.table_hash);
  proto::RadioRows other = p1;
  other.table_hash ^= 0x55u;
  CHECK(st.take(other, 10) == Status::table_bad_offset);
  CHECK_FALSE(st.complete());
}

TEST_CASE("neighbour table: angle + omega x age on our clock, with the smallest delivery delay as the offset") {
  sg::NeighbourTable t;
  proto::RadioPhase p;
  p.angle_left = 1000;
  p.angle_right = 65000;
  p.omega_left = 65536;    // one turn per second
  p.omega_right = -65536;
  // The sender's clock is 5 s behind ours and the first delivery took 3 ms.
  p.local_us = 1000000;
  t.note(2, p, 6003000);
  CHECK(t.offset_us(2) == 5003000u);
  // 100 ms after the sample on its clock: 6554 counts on (1000 + 6553.6), and wrapped for the right leg.
  CHECK(t.angle_at(2, 0, 6103000, 300000) == 1000 + 6553);
  CHECK(t.angle_at(2, 1, 6103000, 300000) == static_cast<uint16_t>(65000 - 6553));
  // A faster delivery (1 ms) lowers the offset at once; a slower one moves it up by 1/16 of the gap.
  p.local_us = 1100000;
  t.note(2, p, 6101000);
  CHECK(t.offset_us(2) == 5001000u);
  p.local_us = 1200000;
  t.note(2, p, 6201000 + 16000);
  CHECK(t.offset_us(2) == 5002000u);
  // Ages are clamped: never negative, never beyond the stale time.
  CHECK(t.angle_at(2, 0, 6000000, 300000) == 1000);
  CHECK(t.angle_at(2, 0, 6202000 + 10000000, 300000) == static_cast<uint16_t>(1000 + 19660));
  CHECK(t.fresh(2, 6217000 + 300000, 300000));
  CHECK_FALSE(t.fresh(2, 6217000 + 300001, 300000));
  CHECK_FALSE(t.heard(3));
  CHECK_FALSE(t.fresh(3, 0, 300000));
  // Clocks compared in 32 bits: a sender whose clock wrapped is still followed.
  sg::NeighbourTable w;
  p.local_us = 0xFFFFFF00u;
  w.note(0, p, 100);
  CHECK(w.angle_at(0, 0, 100 + 50000, 300000) == 1000 + 3276);
}

TEST_CASE("leg velocity from two samples is taken the short way round and clamped") {
  CHECK(sg::omega_cps(65000, 500, 100000) == (65536 - 65000 + 500) * 10);
  CHECK(sg::omega_cps(500, 65000, 100000) == -(65536 - 65000 + 500) * 10);
  CHECK(sg::omega_cps(0, 30000, 1000) == static_cast<int32_t>(proto::kMaxOmegaCps));
  CHECK(sg::omega_cps(0, 100, 0) == 0);
}

namespace {

constexpr uint16_t kBaseL = 800, kBaseR = 900;
constexpr float kW = 300.0f;
constexpr uint32_t kHash = 0xC0FFEE01u;

/// Every frame of one kind in `sent`, opened with the network key (each
/// frame must verify) and decoded.
template <class M>
std::vector<std::pair<proto::RadioHeader, M>> sent_of_kind(const std::vector<Bytes>& sent, proto::RadioKind kind) {
  std::vector<std::pair<proto::RadioHeader, M>> out;
  const sg::Identity id = test_identity(0);
  for (const Bytes& f : sent) {
    proto::RadioHeader h{};
    const uint8_t* body = nullptr;
    size_t len = 0;
    REQUIRE(sg::radio_open(f.data(), f.size(), id.key, id.network_id, &h, &body, &len) == Status::ok);
    M m;
    if (h.kind == kind && proto::decode(body, len, &m) == Status::ok) out.emplace_back(h, m);
  }
  return out;
}

/// Module 3 of 4 in distributed mode: its left leg pulled by module 2's left
/// leg (node 4, weight kW), its right leg by module 1's right leg (node 3,
/// -kW). The test plays the gateway and modules 1 and 2; the module's own
/// legs stand at angle 0.
struct DistModule : LoneModule {
  std::unique_ptr<sg::Module> mod;
  uint32_t gw_counter = 1;
  uint32_t peer_counter = 1;

  DistModule() {
    provision(store, 3);
    mod = std::make_unique<sg::Module>(sg::ModuleConfig{}, clock, pwm, enc, radio, store);
    REQUIRE(mod->begin() == Status::ok);
    proto::RadioControl arm;
    arm.op = proto::RadioOp::arm;
    arm.target = 3;
    from_gateway(arm);
    sg::ModuleRows rows;
    rows.table_hash = kHash;
    rows.module = 3;
    rows.modules = 4;
    rows.tick_period_us = 75000;
    rows.base[0] = kBaseL;
    rows.base[1] = kBaseR;
    rows.src[0] = 4;
    rows.weight[0] = kW;
    rows.src[1] = 3;
    rows.weight[1] = -kW;
    rows.row_begin[1] = 1;
    rows.row_begin[2] = 2;
    proto::RadioRows part;
    sg::rows_part(rows, 0, &part);
    from_gateway(part);
    REQUIRE(mod->staged_hash() == kHash);
    proto::RadioTableSwitch sw;
    sw.op = proto::SwitchOp::commit;
    sw.table_hash = kHash;
    sw.mode = proto::NetMode::distributed;
    sw.delay_us = 1000;
    from_gateway(sw);
    run_ms(2);
    REQUIRE(mod->state() == sg::ModuleState::distributed);
  }
  template <class M>
  void from_gateway(const M& m) {
    radio.hear(seal(m, 7, gw_counter++));
    mod->poll();
  }
  /// Module 2's phase report, angles in counts, sampled now on its clock
  /// (which is ours: no offset in this rig).
  proto::RadioPhase phase(uint16_t left, uint16_t right) {
    proto::RadioPhase p;
    p.local_us = static_cast<uint32_t>(now_us);
    p.angle_left = left;
    p.angle_right = right;
    p.table_hash = kHash;
    p.status = proto::ModuleStatusFlag::armed | proto::ModuleStatusFlag::distributed;
    return p;
  }
  void hear(const Bytes& frame) {
    radio.hear(frame);
    mod->poll();
  }
  void run_ms(int ms) {
    for (int i = 0; i < ms; ++i) {
      now_us += 1000;
      mod->update();
    }
  }
  /// Runs to just past the module's next own tick.
  void next_tick() { run_ms(76); }
  uint16_t left() const { return pwm.comparator(sg::Side::left); }
  uint16_t right() const { return pwm.comparator(sg::Side::right); }
};

}  // namespace

TEST_CASE("in distributed mode a neighbour's report moves the legs by the law, and a silent neighbour stops pulling") {
  DistModule r;
  r.next_tick();
  CHECK(r.left() == kBaseL);  // nobody heard: the sources pull on nobody
  CHECK(r.right() == kBaseR);
  r.hear(seal(r.phase(16384, 16384), 5, 1, 2));  // module 2: a quarter turn ahead
  r.hear(seal(r.phase(16384, 16384), 6, 1, 1));  // module 1 likewise
  r.next_tick();
  CHECK(r.left() == kBaseL + 300);   // base + w sin(pi/2 - 0)
  CHECK(r.right() == kBaseR - 300);
  CHECK(r.mod->own_comparator(sg::Side::left) == r.left());
  // Module 2 falls silent, module 1 goes on. Still pulling while fresh (its
  // angle extrapolated with omega = 0) ...
  for (uint32_t k = 2; k < 6; ++k) {
    r.run_ms(75);
    r.hear(seal(r.phase(16384, 16384), 6, k, 1));
    if (k == 3) {
      CHECK(r.left() == kBaseL + 300);
    }
  }
  // ... and not once it is stale (3.5 ticks): the left leg back at its base,
  // the right one still pulled; module 1 keeps the fail-safe away.
  r.next_tick();
  CHECK(r.left() == kBaseL);
  CHECK(r.right() == kBaseR - 300);
  CHECK(r.mod->state() == sg::ModuleState::distributed);
  // Module 1 silent too: the hold time after its last report, the fail-safe.
  r.run_ms(300);
  CHECK(r.mod->state() == sg::ModuleState::failsafe);
  CHECK(r.left() == 0);
  CHECK(r.right() == 0);
}

TEST_CASE("a neighbour's velocity carries its angle to our tick instant") {
  DistModule r;
  r.next_tick();
  proto::RadioPhase p = r.phase(0, 0);
  p.omega_left = 65536;  // one turn per second
  const uint64_t sampled = r.now_us;
  r.hear(seal(p, 5, 1, 2));
  r.radio.sent.clear();
  r.next_tick();
  // Our tick instant is the sample time of the phase report we sent then.
  uint64_t tick_us = 0;
  for (const auto& [h, mine] : sent_of_kind<proto::RadioPhase>(r.radio.sent, proto::RadioKind::phase)) tick_us = mine.local_us;
  REQUIRE(tick_us > sampled);
  const uint16_t angle = static_cast<uint16_t>(65536 * (tick_us - sampled) / 1000000);
  CHECK(angle > 1000);  // the check below tells a moved angle from the reported one
  const sg::SinCos sc = sg::sincos_counts(angle);
  CHECK(r.left() == sg::to_comparator(static_cast<float>(kBaseL) + kW * sc.s, kBaseL));
}

TEST_CASE("a forged, replayed, impossible or self-addressed phase report changes no state") {
  DistModule r;
  r.hear(seal(r.phase(16384, 16384), 5, 10, 2));
  r.next_tick();
  REQUIRE(r.left() == kBaseL + 300);
  const proto::RadioPhase before = r.mod->neighbours().last(2);
  const uint64_t rx_before = r.mod->neighbours().rx_us(2);
  const uint32_t floor_before = r.mod->neighbour_epoch(2);

  sg::Identity other = test_identity(0);
  other.key[0] ^= 1;
  proto::RadioPhase moved = r.phase(49152, 49152);  // would pull the other way
  const uint32_t bad_tag0 = r.mod->stat(proto::Stat::radio_bad_tag);
  r.hear(seal(moved, 5, 11, 2, other));  // forged: another key
  CHECK(r.mod->stat(proto::Stat::radio_bad_tag) == bad_tag0 + 1);
  const uint32_t replayed0 = r.mod->stat(proto::Stat::radio_replayed);
  r.hear(seal(moved, 5, 10, 2));  // replayed counter
  r.hear(seal(moved, 4, 99, 2));  // an older epoch
  CHECK(r.mod->stat(proto::Stat::radio_replayed) == replayed0 + 2);
  const uint32_t malformed0 = r.mod->stat(proto::Stat::radio_malformed);
  moved.omega_left = static_cast<int32_t>(proto::kMaxOmegaCps) + 1;  // faster than any leg
  r.hear(seal(moved, 5, 12, 2));
  CHECK(r.mod->stat(proto::Stat::radio_malformed) == malformed0 + 1);
  moved.omega_left = 0;
  r.hear(seal(moved, 5, 13, 3));  // our own id as the sender
  proto::RadioControl arm;        // a module may send no control frame but an estop
  arm.op = proto::RadioOp::arm;
  arm.target = sg::kBroadcastId;
  r.hear(seal(arm, 5, 14, 2));
  CHECK(r.mod->stat(proto::Stat::radio_malformed) == malformed0 + 2);

  CHECK(r.mod->neighbours().last(2) == before);
  CHECK(r.mod->neighbours().rx_us(2) == rx_before);
  CHECK(r.mod->neighbour_epoch(2) == floor_before);
  CHECK(r.mod->state() == sg::ModuleState::distributed);
  r.run_ms(76);
  CHECK(r.left() == kBaseL + 300);
  CHECK(r.right() == kBaseR);  // its source is module 1, never heard
  // A valid later frame is still taken: the refused ones moved no window.
  r.hear(seal(r.phase(49152, 49152), 5, 11, 2));
  r.run_ms(76);
  CHECK(r.left() == kBaseL - 300);
}

TEST_CASE("no phase report can move a leg outside the law's clamp") {
  DistModule r;
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> angle(0, 65535);
  std::uniform_int_distribution<int32_t> omega(-static_cast<int32_t>(proto::kMaxOmegaCps),
                                               static_cast<int32_t>(proto::kMaxOmegaCps));
  std::uniform_int_distribution<uint32_t> when(0, 0xFFFFFFFFu);
  for (uint32_t k = 0; k < 300; ++k) {
    proto::RadioPhase p = r.phase(static_cast<uint16_t>(angle(rng)), static_cast<uint16_t>(angle(rng)));
    p.omega_left = omega(rng);
    p.omega_right = omega(rng);
    p.local_us = when(rng);  // any clock the sender claims
    r.hear(seal(p, 5, 100 + k, 2));
    r.run_ms(25);
    CHECK(r.left() >= kBaseL - 300);
    CHECK(r.left() <= kBaseL + 300);
    CHECK(r.right() >= kBaseR - 300);
    CHECK(r.right() <= kBaseR + 300);
  }
}

TEST_CASE("an estop accepted in distributed mode is re-broadcast under the module's own sender, once") {
  DistModule r;
  r.radio.sent.clear();
  proto::RadioControl es;
  es.op = proto::RadioOp::estop;
  es.target = sg::kBroadcastId;
  r.hear(seal(es, 5, 1, 2));  // from a neighbour: honoured like the gateway's
  CHECK(r.mod->estopped());
  r.run_ms(300);
  size_t rebroadcast = 0;
  for (const auto& [h, c] : sent_of_kind<proto::RadioControl>(r.radio.sent, proto::RadioKind::control)) {
    CHECK(h.sender == 3);
    CHECK(c.op == proto::RadioOp::estop);
    ++rebroadcast;
  }
  CHECK(rebroadcast >= 10);  // every 10 ms for 200 ms
  CHECK(rebroadcast <= 21);
  // Latched: a repeat starts no new re-broadcast.
  r.radio.sent.clear();
  r.from_gateway(es);
  r.run_ms(300);
  for (const Bytes& f : r.radio.sent) CHECK(f[1] != static_cast<uint8_t>(proto::RadioKind::control));
  CHECK(r.left() == 0);
  CHECK(r.right() == 0);
}

TEST_CASE("a module keeps a persisted replay floor per neighbour: after its reboot no report recorded before is taken") {
  DistModule r;
  r.hear(seal(r.phase(16384, 16384), 5, 10, 2));
  REQUIRE(r.mod->neighbours().heard(2));
  CHECK(r.mod->neighbour_epoch(2) == 5);
  CHECK(r.mod->neighbour_epoch(1) == 0);
  // Reboot: RAM gone, the store kept.
  r.mod = std::make_unique<sg::Module>(sg::ModuleConfig{}, r.clock, r.pwm, r.enc, r.radio, r.store);
  REQUIRE(r.mod->begin() == Status::ok);
  CHECK(r.mod->neighbour_epoch(2) == 5);
  const uint32_t replayed0 = r.mod->stat(proto::Stat::radio_replayed);
  r.hear(seal(r.phase(16384, 16384), 5, 11, 2));  // a later counter of the recorded epoch: could be a recording
  CHECK(r.mod->stat(proto::Stat::radio_replayed) == replayed0 + 1);
  CHECK_FALSE(r.mod->neighbours().heard(2));
  r.hear(seal(r.phase(16384, 16384), 6, 0, 2));  // a newer epoch is trusted
  CHECK(r.mod->neighbours().heard(2));
  CHECK(r.mod->neighbour_epoch(2) == 6);
}

TEST_CASE("a neighbour that hears nobody since its boot gets one new epoch of ours per epoch of its own") {
  DistModule r;
  const uint32_t e0 = r.mod->epoch();
  proto::RadioPhase p = r.phase(0, 0);
  p.status |= proto::ModuleStatusFlag::unheard;
  r.hear(seal(p, 5, 1, 2));
  CHECK(r.mod->epoch() == e0 + 1);
  r.hear(seal(p, 5, 2, 2));  // the same epoch of it again: no second bump
  CHECK(r.mod->epoch() == e0 + 1);
  r.hear(seal(p, 6, 0, 2));  // it rebooted again
  CHECK(r.mod->epoch() == e0 + 2);
  p.status = proto::ModuleStatusFlag::armed;
  r.hear(seal(p, 7, 0, 2));  // hears fine: nothing to do
  CHECK(r.mod->epoch() == e0 + 2);
  CHECK(sgtest::stored_u32(r.store, sg::StoreKey::boot_epoch) == e0 + 2);  // persisted before use
}
