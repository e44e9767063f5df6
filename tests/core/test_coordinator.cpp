#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <string>

#include "sg/sim/world.hpp"
#include "test_kit.hpp"
#include "sg/coordinator.hpp"
#include "sg/crc32c.hpp"
#include "sg/fast_math.hpp"
#include "sg/module.hpp"
#include "table_builder.hpp"

using namespace sgtest;
namespace proto = sg::proto;
using sg::Status;

namespace {

/// A coordinator and n real modules in the emulator's world.
struct World {
  MemorySerial serial;
  sg::sim::World world;
  SendCounter coord_sent{0};  // frames the coordinator put on air
  uint16_t seq = 1;

  explicit World(int n_modules, bool provisioned = true) : world(rig_options(n_modules, provisioned), serial, nullptr) {
    REQUIRE(world.begin() == Status::ok);
    world.radio().observer = &coord_sent;
  }
  sg::Coordinator& coord() { return world.coordinator(); }
  sg::Module& module(size_t m) { return world.module(m); }
  const SimPwm& pwm(size_t m) { return world.pwm(m); }
  void reboot_module(size_t m) { REQUIRE(world.power_on_module(m) == Status::ok); }
  /// Advances world time, running everything as the emulator does.
  void run_us(uint64_t us) {
    const uint64_t until = world.now_us() + us;
    while (world.now_us() < until) world.step();
  }
  template <class M>
  std::vector<OutFrame> request(const M& m) {
    drain_frames(serial);
    send_request(serial, m, seq++);
    coord().poll();
    return drain_frames(serial);
  }
  /// The single reply to a request (events such as telemetry are skipped).
  template <class M>
  OutFrame ask(const M& m) {
    const uint16_t s = seq;
    auto frames = request(m);
    for (const OutFrame& f : frames)
      if (f.seq == s && f.msg_id != proto::Telemetry::kId && f.msg_id != proto::LearnerEvent::kId) return f;
    FAIL("no reply");
    return {};
  }
  template <class M>
  void expect_ack(const M& m) {
    const OutFrame f = ask(m);
    if (f.msg_id == proto::Nack::kId) {
      proto::Nack n;
      REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &n) == Status::ok);
      FAIL("nack " << sg::status_name(n.status) << ": " << std::string(n.reason.data, n.reason.size));
    }
    REQUIRE(f.msg_id == proto::Ack::kId);
  }
  template <class M>
  proto::Nack expect_nack(const M& m) {
    const OutFrame f = ask(m);
    REQUIRE(f.msg_id == proto::Nack::kId);
    proto::Nack n;
    REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &n) == Status::ok);
    CHECK(n.reason.size > 0);
    return n;
  }
  void upload(const Bytes& blob, uint32_t hash_override = 0, bool commit = true) {
    proto::TableBegin b;
    b.total_len = static_cast<uint32_t>(blob.size());
    b.hash = hash_override ? hash_override : sg::crc32c(blob.data(), blob.size());
    expect_ack(b);
    for (size_t off = 0; off < blob.size(); off += 1000) {
      proto::TableChunk c;
      c.offset = static_cast<uint32_t>(off);
      const size_t n = std::min<size_t>(1000, blob.size() - off);
      c.data.size = static_cast<uint16_t>(n);
      std::copy(blob.begin() + off, blob.begin() + off + n, c.data.data);
      expect_ack(c);
    }
    if (commit) {
      proto::TableCommit cm;
      cm.hash = b.hash;
      expect_ack(cm);
    }
  }
  void run_op(proto::RunOp op) {
    proto::RunControl rc;
    rc.op = op;
    expect_ack(rc);
  }
};

template <class M>
M decode_as(const OutFrame& f) {
  REQUIRE(f.msg_id == M::kId);
  M m;
  REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &m) == Status::ok);
  return m;
}

}  // namespace

TEST_CASE("hello answers info; a mismatching fingerprint locks every other request until a matching hello") {
  World w(0);
  proto::Hello h;
  h.protocol_version = proto::kProtocolVersion;
  h.fingerprint = proto::kFingerprint;
  auto info = decode_as<proto::Info>(w.ask(h));
  CHECK(info.fingerprint == proto::kFingerprint);
  CHECK(info.max_edges == 8192);
  CHECK(info.tick_period_us == proto::kTickDefaultUs);
  h.fingerprint ^= 1;
  info = decode_as<proto::Info>(w.ask(h));  // still readable by a mismatched peer
  CHECK(w.coord().fingerprint_locked());
  CHECK(w.expect_nack(proto::GetStats{}).status == Status::fingerprint_mismatch);
  h.fingerprint ^= 1;
  w.ask(h);
  auto stats = decode_as<proto::Stats>(w.ask(proto::GetStats{}));
  CHECK(stats.counters.size == proto::kStatCount);  // every counter, the radio driver's included
  CHECK(stats.counters.data[static_cast<int>(proto::Stat::serial_frames_rx)] == 5);
}

TEST_CASE("malformed and unknown requests are refused by name") {
  World w(0);
  uint8_t buf[64];
  size_t len = 0;
  REQUIRE(sg::serial_encode(0x7E, 9, nullptr, 0, buf, sizeof buf, &len) == Status::ok);
  w.serial.in.insert(w.serial.in.end(), buf, buf + len);
  const uint8_t short_tick[2] = {1, 2};
  REQUIRE(sg::serial_encode(proto::SetTick::kId, 10, short_tick, 2, buf, sizeof buf, &len) == Status::ok);
  w.serial.in.insert(w.serial.in.end(), buf, buf + len);
  w.coord().poll();
  auto frames = drain_frames(w.serial);
  REQUIRE(frames.size() == 2);
  CHECK(decode_as<proto::Nack>(frames[0]).status == Status::unknown_message);
  CHECK(frames[0].seq == 9);
  CHECK(decode_as<proto::Nack>(frames[1]).status == Status::bad_length);
  proto::SetTick st;
  st.period_us = 4999;
  CHECK(w.expect_nack(st).status == Status::bad_tick_period);
  st.period_us = 5000;
  w.expect_ack(st);
  CHECK(w.coord().tick_period_us() == 5000);
  CHECK(w.expect_nack(proto::SimStep{}).status == Status::unsupported);
  CHECK(w.expect_nack(proto::SimRadio{}).status == Status::unsupported);
}

TEST_CASE("table upload: swapped in only at the tick boundary, read back byte for byte") {
  World w(2);
  const Bytes blob = make_table(2, 0, {1000, 1100, 1200, 1300}, {{0, 2, 50.0f}, {2, 0, 50.0f}});
  w.upload(blob);
  CHECK(w.coord().table_pending());
  CHECK(w.coord().table_hash() == 0);
  CHECK((w.coord().state_flags() & proto::StateFlag::table_pending) != 0);
  proto::TableBegin again;  // a second table must wait for the swap
  again.total_len = 10;
  CHECK(w.expect_nack(again).status == Status::busy);
  w.coord().tick();
  CHECK(w.coord().table_hash() == sg::crc32c(blob.data(), blob.size()));
  CHECK(w.coord().module_count() == 2);
  proto::TableRead rd;
  rd.offset = 4;
  rd.max_len = 100;
  auto data = decode_as<proto::TableData>(w.ask(rd));
  CHECK(data.total_len == blob.size());
  REQUIRE(data.data.size == blob.size() - 4);
  CHECK(Bytes(data.data.data, data.data.data + data.data.size) == Bytes(blob.begin() + 4, blob.end()));
  CHECK(w.coord().stat(proto::Stat::tables_applied) == 1);
}

TEST_CASE("a rejected table names the problem and leaves the running table untouched") {
  World w(2);
  const Bytes good = make_table(2, 0, {1000, 1000, 1000, 1000}, {{0, 2, 50.0f}});
  w.upload(good);
  w.coord().tick();
  const uint32_t hash = w.coord().table_hash();
  const Bytes dup = make_table(2, 0, {1000, 1000, 1000, 1000}, {{0, 2, 50.0f}, {1, 3, 1.0f}, {0, 2, 5.0f}});
  w.upload(dup, 0, false);
  proto::TableCommit cm;
  cm.hash = sg::crc32c(dup.data(), dup.size());
  const proto::Nack n = w.expect_nack(cm);
  CHECK(n.status == Status::table_duplicate_edge);
  CHECK(n.detail == 2);
  w.coord().tick();
  CHECK(w.coord().table_hash() == hash);
  CHECK(w.coord().stat(proto::Stat::tables_rejected) == 1);
  // announced hash that does not match the bytes
  w.upload(good, 0x12345678, false);
  cm.hash = 0x12345678;
  CHECK(w.expect_nack(cm).status == Status::table_hash_mismatch);
  // chunk out of order, chunk without begin, commit without transfer
  proto::TableChunk c;
  c.offset = 0;
  CHECK(w.expect_nack(c).status == Status::bad_state);
  CHECK(w.expect_nack(cm).status == Status::bad_state);
  proto::TableBegin b;
  b.total_len = static_cast<uint32_t>(good.size());
  b.hash = sg::crc32c(good.data(), good.size());
  w.expect_ack(b);
  c.offset = 5;
  c.data.size = 3;
  CHECK(w.expect_nack(c).status == Status::table_bad_offset);
  b.total_len = static_cast<uint32_t>(sg::kMaxTableBlob + 1);
  CHECK(w.expect_nack(b).status == Status::table_capacity);
  w.expect_ack(proto::TableAbort{});
  CHECK(w.coord().table_hash() == hash);
}

TEST_CASE("atomic swap: the tick after a commit uses every part of the new table, the one before none") {
  World w(2);
  w.upload(make_table(2, 0, {100, 200, 300, 400}, {}));
  w.coord().tick();
  w.run_op(proto::RunOp::start);
  w.run_us(200000);
  for (int i = 0; i < 4; ++i) REQUIRE(w.coord().comparator(i) == 100 * (i + 1));
  const Bytes next = make_table(2, 10000, {1500, 1600, 1700, 1800}, {});
  w.upload(next);
  // committed, but until the tick boundary nothing of it is used
  CHECK(w.coord().comparator(0) == 100);
  CHECK(w.coord().tick_period_us() == proto::kTickDefaultUs);
  w.coord().tick();
  for (int i = 0; i < 4; ++i) CHECK(w.coord().comparator(i) == 1500 + 100 * i);
  CHECK(w.coord().tick_period_us() == 10000);
  CHECK(w.coord().table_hash() == sg::crc32c(next.data(), next.size()));
}

TEST_CASE("set_bases makes a new table at the next tick; bad values are refused") {
  World w(2);
  w.upload(make_table(2, 0, {100, 200, 300, 400}, {}));
  w.coord().tick();
  const uint32_t h0 = w.coord().table_hash();
  proto::SetBases sb;
  sb.first = 1;
  sb.bases.size = 2;
  sb.bases.data[0] = 777;
  sb.bases.data[1] = 2001;
  proto::Nack n = w.expect_nack(sb);
  CHECK(n.status == Status::table_bad_comparator);
  CHECK(n.detail == 2);
  sb.first = 3;
  sb.bases.data[1] = 5;
  CHECK(w.expect_nack(sb).status == Status::bad_field);
  sb.first = 1;
  w.expect_ack(sb);
  CHECK(w.coord().table().base(1) == 200);
  w.coord().tick();
  CHECK(w.coord().table().base(1) == 777);
  CHECK(w.coord().table().base(2) == 5);
  CHECK(w.coord().table_hash() != h0);
}

TEST_CASE("closed loop: modules are armed, commanded by the law, reported and tracked") {
  World w(2);
  // module 0 left and module 1 left pull on each other
  w.upload(make_table(2, 0, {1000, 1000, 1000, 1000}, {{2, 0, 200.0f}, {0, 2, 150.0f}}));
  w.world.leg(0).set_angle_rad(0.0f);
  w.world.leg(2).set_angle_rad(static_cast<float>(M_PI / 2));
  proto::RunControl rc;
  rc.op = proto::RunOp::start;
  w.expect_ack(rc);
  w.run_us(400000);
  CHECK(w.module(0).armed());
  CHECK(w.module(1).armed());
  CHECK(w.coord().comparator(0) == 1200);  // 1000 + 200 sin(pi/2 - 0)
  CHECK(w.pwm(0).comparator(sg::Side::left) == 1200);
  CHECK(w.pwm(0).comparator(sg::Side::right) == 1000);
  CHECK(w.coord().comparator(2) == 850);  // 1000 + 150 sin(0 - pi/2)
  CHECK(w.pwm(1).comparator(sg::Side::left) == 850);
  CHECK((w.coord().node_flags(0) & proto::NodeFlag::active) != 0);
  CHECK((w.coord().node_flags(0) & proto::NodeFlag::missing) == 0);
  auto frames = drain_frames(w.serial);
  int telemetry = 0;
  proto::Telemetry last;
  for (const OutFrame& f : frames)
    if (f.msg_id == proto::Telemetry::kId) {
      ++telemetry;
      last = decode_as<proto::Telemetry>(f);
    }
  CHECK(telemetry >= 5);
  CHECK(last.cmp.size == 4);
  CHECK(last.cmp.data[0] == 1200);
  CHECK(last.angle.data[2] == sg::rad_to_counts(static_cast<float>(M_PI / 2)));
  CHECK((last.state & proto::StateFlag::running) != 0);

  SUBCASE("stale-angle rule: a deactivated module keeps its base, its last angle still drives others") {
    proto::ModuleControl mc;
    mc.module = 1;
    mc.op = proto::ModuleOp::deactivate;
    w.expect_ack(mc);
    w.run_us(300000);
    CHECK(w.module(1).deactivated());
    const uint16_t frozen = w.coord().angle_counts(2);
    w.world.leg(2).set_angle_rad(3.0f);  // it moves, but it no longer tells anyone
    w.run_us(300000);
    CHECK(w.coord().angle_counts(2) == frozen);
    CHECK(w.coord().comparator(0) == 1200);  // still pulled by the last known angle
    CHECK(w.coord().comparator(2) == 1000);
    CHECK(w.pwm(1).comparator(sg::Side::left) == 1000);   // base from the control frame
    CHECK((w.coord().node_flags(2) & proto::NodeFlag::active) == 0);
    CHECK((w.coord().node_flags(2) & proto::NodeFlag::stale) != 0);
    mc.op = proto::ModuleOp::reactivate;
    w.expect_ack(mc);
    w.run_us(300000);
    CHECK_FALSE(w.module(1).deactivated());
    CHECK(w.coord().angle_counts(2) == sg::rad_to_counts(3.0f));
  }
  SUBCASE("a silent module becomes missing: its legs get their base and its frozen angle pulls nobody") {
    w.world.power_off_module(1);  // module 1 powered off: it neither hears nor reports
    w.run_us(75000 * 3);
    CHECK((w.coord().node_flags(2) & proto::NodeFlag::missing) == 0);
    CHECK(w.coord().comparator(0) == 1200);  // not missing yet: the last angle is used
    w.run_us(75000 * 3);
    CHECK((w.coord().node_flags(2) & proto::NodeFlag::missing) != 0);
    CHECK(w.coord().comparator(0) == 1000);  // missing: its stopped legs no longer pull module 0
    CHECK(w.coord().comparator(2) == 1000);  // missing: base, no law
  }
  SUBCASE("a rebooted module is brought back with a new coordinator epoch") {
    const uint32_t e0 = w.coord().epoch();
    w.reboot_module(0);
    w.run_us(600000);
    CHECK(w.coord().epoch() > e0);
    CHECK(w.module(0).armed());
    CHECK(w.pwm(0).comparator(sg::Side::left) == 1200);
  }
}

TEST_CASE("emergency stop: latched, persisted, repeated from poll, reaches every module; arm clears it") {
  World w(3);
  w.upload(make_table(3, 0, {1000, 1000, 1000, 1000, 1000, 1000}, {}));
  w.run_op(proto::RunOp::start);
  w.run_us(300000);
  REQUIRE(w.pwm(2).comparator(sg::Side::left) == 1000);
  const uint64_t before = w.coord_sent.sent;
  w.run_op(proto::RunOp::estop);
  w.run_us(200000);
  // count control frames sent during the first 200 ms (besides 2-3 ticks of commands)
  const uint64_t sent = w.coord_sent.sent - before;
  CHECK(sent >= 15);
  for (size_t m = 0; m < w.world.modules(); ++m) {
    CHECK(w.module(m).estopped());
    CHECK(w.pwm(m).comparator(sg::Side::left) == 0);
    CHECK(w.pwm(m).comparator(sg::Side::right) == 0);
  }
  CHECK(w.coord().estopped());
  CHECK_FALSE(w.coord().running());
  CHECK(stored_u32(w.world.coordinator_store(), sg::StoreKey::estop) == 1);
  CHECK(w.expect_nack(proto::RunControl{proto::RunOp::start}).status == Status::estop_latched);
  // survives a coordinator reboot
  REQUIRE(w.world.power_on_coordinator() == Status::ok);
  CHECK(w.coord().estopped());
  w.run_op(proto::RunOp::arm);
  CHECK_FALSE(w.coord().estopped());
  w.upload(make_table(3, 0, {1000, 1000, 1000, 1000, 1000, 1000}, {}));
  w.run_op(proto::RunOp::start);
  w.run_us(400000);
  for (size_t m = 0; m < w.world.modules(); ++m) {
    CHECK_FALSE(w.module(m).estopped());
    CHECK(w.pwm(m).comparator(sg::Side::left) == 1000);
  }
}

TEST_CASE("start needs a provisioned coordinator; provision stores the identity") {
  World w(0, false);
  CHECK_FALSE(w.coord().provisioned());
  CHECK(w.expect_nack(proto::RunControl{proto::RunOp::start}).status == Status::not_provisioned);
  proto::Provision p;
  p.network_id = 77;
  for (int i = 0; i < 16; ++i) p.key[i] = static_cast<uint8_t>(i);
  w.expect_ack(p);
  CHECK(w.coord().provisioned());
  sg::Identity id;
  REQUIRE(sg::load_identity(w.world.coordinator_store(), &id) == Status::ok);
  CHECK(id.network_id == 77);
  w.run_op(proto::RunOp::start);
}

TEST_CASE("calibration and learner requests") {
  World w(2);
  w.upload(make_table(2, 0, {1000, 1000, 1000, 1000}, {}));
  w.coord().tick();
  proto::CalibSet cs;
  cs.node = 3;
  cs.c0 = 0.5f;
  cs.c1 = 0.001f;
  cs.c2 = 0.0f;
  cs.cmp_min = 300;
  cs.cmp_max = 1800;
  w.expect_ack(cs);
  proto::CalibGet cg;
  cg.node = 3;
  auto cd = decode_as<proto::CalibData>(w.ask(cg));
  CHECK(cd.valid == 1);
  CHECK(cd.c1 == 0.001f);
  CHECK(cd.cmp_max == 1800);
  cg.node = 2;
  CHECK(decode_as<proto::CalibData>(w.ask(cg)).valid == 0);
  cs.cmp_min = 1900;
  CHECK(w.expect_nack(cs).status == Status::bad_field);

  proto::LearnerCandidates lc;
  lc.clear = 1;
  lc.left.size = lc.right.size = lc.sign.size = 2;
  lc.left.data[0] = 0;
  lc.right.data[0] = 3;
  lc.sign.data[0] = 1;
  lc.left.data[1] = 2;
  lc.right.data[1] = 5;  // node 5 is outside a 2-module table
  lc.sign.data[1] = -1;
  proto::Nack n = w.expect_nack(lc);
  CHECK(n.status == Status::learner_bad_candidate);
  CHECK(n.detail == 1);
  lc.right.data[1] = 1;
  w.expect_ack(lc);
  proto::LearnerConfig cfg;
  cfg.target_rad = 0.0f;
  cfg.weight = 30.0f;
  cfg.period_ms = 150;
  cfg.epsilon_rad = 0.5f;
  cfg.ucb_c = 0.5f;
  cfg.lock_cycles = 2;
  w.expect_ack(cfg);
  w.expect_ack(proto::LearnerControl{proto::LearnerOp::start});
  w.run_op(proto::RunOp::start);
  w.run_us(400000);
  auto frames = drain_frames(w.serial);
  int events = 0;
  for (const OutFrame& f : frames)
    if (f.msg_id == proto::LearnerEvent::kId) ++events;
  CHECK(events >= 2);
  auto st = decode_as<proto::LearnerState>(w.ask(proto::LearnerStatus{}));
  CHECK(st.candidates == 2);
  CHECK(st.decisions >= 2);
}
