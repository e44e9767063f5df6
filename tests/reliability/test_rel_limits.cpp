// Output limits hold for any input. A module is fed
// authenticated frames with random and hostile contents (out-of-range
// comparators, huge steps, random periods, random body bytes); a
// coordinator runs the law on random tables with extreme weights and random
// reported angles. No comparator outside 0..TOP may ever reach a PWM or the air.
#include <doctest/doctest.h>

#include "rel_rig.hpp"

using namespace rel;

namespace {

uint16_t hostile_cmp(Rng& rng, uint16_t prev) {
  switch (rng.below(6)) {
    case 0: return 0xFFFF;
    case 1: return static_cast<uint16_t>(proto::kTop + 1 + rng.below(0xFFFF - proto::kTop - 1));
    case 2: return prev > proto::kTop / 2 ? 0 : proto::kTop;  // a huge step
    case 3: return 0;
    case 4: return proto::kTop;
    default: return static_cast<uint16_t>(rng.next());
  }
}

}  // namespace

TEST_CASE("no module output leaves 0..TOP for random and malformed authenticated commands") {
  const uint64_t n = trials(20000, 1000000);
  sgtest::LoneModule dev;
  auto& [now_us, clock, pwm, enc, radio, store] = dev;
  sgtest::provision(store, 3);
  sg::Module mod(sg::ModuleConfig{}, clock, pwm, enc, radio, store);
  REQUIRE(mod.begin() == Status::ok);
  Rng rng(seed_base() * 333);
  uint32_t counter = 1;
  uint16_t prev = 0;
  uint64_t applied_high = 0;  // writes of a comparator >= TOP/2: commands really drove the legs
  uint64_t bad_applied = 0;
  const sg::Identity id = sgtest::test_identity(0);
  for (uint64_t i = 0; i < n; ++i) {
    const uint32_t pick = rng.below(10);
    Bytes f;
    if (pick < 6) {
      proto::RadioCommand c;
      c.tick = static_cast<uint32_t>(rng.next());
      c.period_us = rng.chance(0.5) ? 75000 : static_cast<uint32_t>(rng.next());
      c.state = static_cast<uint8_t>(rng.chance(0.02) ? rng.byte() : 1);  // rarely the estop bit
      c.first = static_cast<uint8_t>(rng.chance(0.7) ? 6 - rng.below(7) : rng.byte());
      c.cmp.size = static_cast<uint16_t>(rng.below(65));
      for (size_t k = 0; k < c.cmp.size; ++k) c.cmp.data[k] = prev = hostile_cmp(rng, prev);
      f = sgtest::seal(c, 5, counter++, 254, id);
    } else if (pick < 8) {
      proto::RadioControl c;
      c.op = rng.chance(0.7) ? proto::RadioOp::arm : static_cast<proto::RadioOp>(1 + rng.below(4));
      c.target = rng.chance(0.8) ? 3 : rng.byte();
      c.base_left = hostile_cmp(rng, prev);
      c.base_right = hostile_cmp(rng, prev);
      f = sgtest::seal(c, 5, counter++, 254, id);
    } else if (pick < 9) {
      proto::RadioHeartbeat hb;
      hb.tick = static_cast<uint32_t>(rng.next());
      hb.state = rng.byte();
      f = sgtest::seal(hb, 5, counter++, 254, id);
    } else {
      // Random body bytes under a valid tag: the body decoder must refuse or bound them.
      proto::RadioHeader h;
      h.version = proto::kRadioVersion;
      h.kind = static_cast<proto::RadioKind>(1 + rng.below(4));
      h.network_id = id.network_id;
      h.sender = 254;
      h.epoch = 5;
      h.counter = counter++;
      uint8_t body[200];
      const size_t blen = rng.below(sizeof body);
      for (size_t k = 0; k < blen; ++k) body[k] = rng.byte();
      uint8_t buf[256];
      size_t len = 0;
      REQUIRE(sg::radio_seal(h, body, blen, id.key, buf, sizeof buf, &len) == Status::ok);
      f.assign(buf, buf + len);
    }
    radio.hear(f);
    mod.poll();
    now_us += rng.below(40000);
    mod.update();
    for (int s = 0; s < 2; ++s) {
      if (mod.applied_comparator(static_cast<sg::Side>(s)) > proto::kTop) ++bad_applied;
    }
    if (pwm.comparator(sg::Side::left) >= proto::kTop / 2 || pwm.comparator(sg::Side::right) >= proto::kTop / 2) ++applied_high;
  }
  figure("module PWM writes outside 0..TOP", static_cast<double>(pwm.rejected_writes()), "writes", "0", pwm.rejected_writes() == 0, n);
  figure("module PWM writes in total", static_cast<double>(pwm.writes()), "writes", "(info)", true, n);
  figure("frames after which a leg ran at >= TOP/2 (hostile commands were applied, clamped)",
         static_cast<double>(applied_high), "frames", "> 0", applied_high > 0, n);
  CHECK(pwm.rejected_writes() == 0);
  CHECK(bad_applied == 0);
  CHECK(applied_high > 0);
  CHECK(pwm.writes() > n / 100);
}

namespace {

/// A random valid table with extreme weights.
Bytes extreme_table(Rng& rng) {
  const uint8_t modules = static_cast<uint8_t>(1 + rng.below(64));
  const size_t nodes = 2u * modules;
  std::vector<uint16_t> bases(nodes);
  for (auto& b : bases) b = static_cast<uint16_t>(rng.below(proto::kTop + 1));
  std::vector<sgtest::TestEdge> edges;
  std::vector<bool> seen(nodes * nodes, false);
  const size_t want = rng.below(600);
  for (size_t k = 0; k < want; ++k) {
    const uint8_t s = static_cast<uint8_t>(rng.below(static_cast<uint32_t>(nodes)));
    const uint8_t d = static_cast<uint8_t>(rng.below(static_cast<uint32_t>(nodes)));
    if (s == d || seen[s * nodes + d]) continue;
    seen[s * nodes + d] = true;
    const float big = static_cast<float>(proto::kMaxAbsWeight);
    const float w = rng.chance(0.5) ? (rng.chance(0.5) ? big : -big) : static_cast<float>((rng.uniform() * 2 - 1) * big);
    edges.push_back({s, d, w});
  }
  return sgtest::make_table(modules, rng.chance(0.5) ? 0 : 75000, bases, edges);
}

}  // namespace

TEST_CASE("the law never commands outside 0..TOP, and non-finite or oversized weights never reach it") {
  const uint64_t n = trials(3000, 200000);  // ticks
  sgtest::LoneCoordinator dev;
  sgtest::provision(dev.store, 0);
  sg::Coordinator c(sg::CoordinatorConfig{}, dev.clock, dev.radio, dev.serial, dev.store);
  REQUIRE(c.begin() == Status::ok);
  Rng rng(seed_base() * 444);
  uint16_t seq = 1;
  auto request_status = [&](const auto& m) {
    dev.serial.out.clear();
    sgtest::send_request(dev.serial, m, seq++);
    c.poll();
    Status st = Status::timeout;
    for (const auto& f : sgtest::drain_frames(dev.serial)) {
      if (f.msg_id == proto::Ack::kId) st = Status::ok;
      if (f.msg_id == proto::Nack::kId) {
        proto::Nack nk;
        REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &nk) == Status::ok);
        st = nk.status;
      }
    }
    return st;
  };
  auto push = [&](const Bytes& blob) { return sgtest::upload_table(blob, request_status); };
  proto::RunControl start;
  start.op = proto::RunOp::start;
  REQUIRE(request_status(start) == Status::ok);
  uint64_t over_top = 0, air_over_top = 0, commands_seen = 0, nonfinite_accepted = 0, bad_base_accepted = 0;
  uint32_t report_counter = 1;
  const sg::Identity id = sgtest::test_identity(0);
  for (uint64_t t = 0; t < n; ++t) {
    if (t % 50 == 0) {
      // the same table with one weight made NaN, inf or too large must be refused whole
      Bytes bad = extreme_table(rng);
      const size_t modules = bad[1];
      const size_t edges = static_cast<size_t>(bad[8] | (bad[9] << 8));
      if (edges > 0) {
        const size_t at = 10 + 4 * modules + 6 * rng.below(static_cast<uint32_t>(edges)) + 2;
        const float vals[4] = {std::nanf(""), INFINITY, -INFINITY, 1.5e5f};
        std::memcpy(&bad[at], &vals[rng.below(4)], 4);
        if (push(bad) != Status::table_bad_weight) ++nonfinite_accepted;
      }
      REQUIRE(push(extreme_table(rng)) == Status::ok);
      proto::SetBases sb;  // refused even while a table is pending
      sb.first = 0;
      sb.bases.size = 1;
      sb.bases.data[0] = static_cast<uint16_t>(proto::kTop + 1 + rng.below(60000));
      if (request_status(sb) != Status::table_bad_comparator) ++bad_base_accepted;
    }
    // random, also garbage, angles from random modules
    for (int k = 0; k < 4; ++k) {
      proto::RadioReport rep;
      rep.tick = c.tick_index();
      rep.angle_left = static_cast<uint16_t>(rng.next());
      rep.angle_right = static_cast<uint16_t>(rng.next());
      rep.status = 1;
      dev.radio.hear(sgtest::seal(rep, 1, report_counter++, static_cast<uint8_t>(rng.below(64)), id));
    }
    dev.radio.sent.clear();
    c.poll();
    dev.now_us += 75000;
    c.tick();
    for (size_t i = 0; i < sg::kMaxNodes; ++i)
      if (c.comparator(i) > proto::kTop) ++over_top;
    for (const Bytes& f : dev.radio.sent) {
      proto::RadioHeader h;
      const uint8_t* body = nullptr;
      size_t blen = 0;
      REQUIRE(sg::radio_open(f.data(), f.size(), id.key, id.network_id, &h, &body, &blen) == Status::ok);
      if (h.kind != proto::RadioKind::command) continue;
      proto::RadioCommand cmd;
      REQUIRE(proto::decode(body, blen, &cmd) == Status::ok);
      ++commands_seen;
      for (size_t k = 0; k < cmd.cmp.size; ++k)
        if (cmd.cmp.data[k] > proto::kTop) ++air_over_top;
    }
  }
  figure("law comparators outside 0..TOP (random tables, |w| up to MAX_ABS_WEIGHT, random angles)",
         static_cast<double>(over_top), "node-ticks", "0", over_top == 0, n);
  figure("radio command comparators outside 0..TOP", static_cast<double>(air_over_top), "values", "0", air_over_top == 0, n);
  figure("tables with a NaN/inf/oversized weight accepted", static_cast<double>(nonfinite_accepted), "tables", "0",
         nonfinite_accepted == 0, n);
  figure("set_bases above TOP accepted", static_cast<double>(bad_base_accepted), "requests", "0", bad_base_accepted == 0, n);
  CHECK(commands_seen > 0);
  CHECK(over_top == 0);
  CHECK(air_over_top == 0);
  CHECK(nonfinite_accepted == 0);
  CHECK(bad_base_accepted == 0);
}
