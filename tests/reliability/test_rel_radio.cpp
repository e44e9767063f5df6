// The radio's replay window against a channel that duplicates and reorders
// frames, and against forgeries: neither may make a module apply a command
// twice, apply an older one over a newer one, or apply one it cannot authenticate.
#include <doctest/doctest.h>

#include <map>
#include <utility>

#include "accept_log.hpp"

using namespace rel;

namespace {

struct Pair {
  uint32_t epoch = 0, counter = 0;
  bool operator<(const Pair& o) const { return epoch != o.epoch ? epoch < o.epoch : counter < o.counter; }
  bool operator<=(const Pair& o) const { return !(o < *this); }
};

}  // namespace

TEST_CASE("with 10 % duplicated and 10 % reordered frames each counter is applied once, never older over newer, and duplicates are counted") {
  const uint64_t seconds = trials(8, 300);
  RigOptions o;
  o.seed = seed_base() * 55;
  Rig r(o);
  RadioParams noisy = clean_channel();
  noisy.duplicate = 0.10;
  noisy.reorder = 0.10;
  noisy.hold_timeout_us = 30000;
  r.bus().set_params(noisy);
  AcceptLog acc(r);
  r.bus().observer = &acc;
  const sg::Identity id = sgtest::test_identity(0);
  // newest accepted command comparators per module, newest accepted report angles per module
  std::vector<int> cmd_left(r.modules(), -1), cmd_right(r.modules(), -1);
  std::vector<int> rep_left(r.modules(), -1), rep_right(r.modules(), -1);
  uint64_t stale_output = 0, stale_angle = 0, checked = 0;
  size_t seen = 0;
  bool judging = false;  // from the mark below on
  r.on_step = [&] {
    acc.close_all();
    if (!judging) return;
    for (; seen < acc.log.size(); ++seen) {
      const Taken& t = acc.log[seen];
      if (!t.accepted) continue;
      proto::RadioHeader h;
      const uint8_t* body = nullptr;
      size_t blen = 0;
      REQUIRE(sg::radio_open(t.frame.data(), t.frame.size(), id.key, id.network_id, &h, &body, &blen) == Status::ok);
      if (t.endpoint == 0 && h.kind == proto::RadioKind::report) {
        proto::RadioReport rep;
        REQUIRE(proto::decode(body, blen, &rep) == Status::ok);
        rep_left[h.sender] = rep.angle_left;
        rep_right[h.sender] = rep.angle_right;
      } else if (t.endpoint > 0 && h.kind == proto::RadioKind::command) {
        proto::RadioCommand c;
        REQUIRE(proto::decode(body, blen, &c) == Status::ok);
        const size_t m = t.endpoint - 1;
        if (2 * m + 1 < static_cast<size_t>(c.first) + c.cmp.size && 2 * m >= c.first) {
          cmd_left[m] = c.cmp.data[2 * m - c.first];
          cmd_right[m] = c.cmp.data[2 * m + 1 - c.first];
        }
      }
    }
    for (size_t m = 0; m < r.modules(); ++m) {
      const sg::Module& mod = r.module(m);
      if (mod.armed() && !mod.failsafe() && !mod.estopped() && cmd_left[m] >= 0) {
        ++checked;
        if (r.pwm(m).comparator(sg::Side::left) != cmd_left[m] || r.pwm(m).comparator(sg::Side::right) != cmd_right[m]) ++stale_output;
      }
      if (rep_left[m] >= 0 && (r.coord().angle_counts(2 * m) != rep_left[m] || r.coord().angle_counts(2 * m + 1) != rep_right[m]))
        ++stale_angle;
    }
  };
  r.start_default();
  r.run_us(100000);  // the table is in: from here a refused report is a replay or was overtaken
  const uint32_t counted_before = [&] {
    uint32_t c = r.coord().stat(proto::Stat::radio_replayed);
    for (size_t md = 0; md < r.modules(); ++md) c += r.module(md).stat(proto::Stat::radio_replayed);
    return c;
  }();
  // Observed from the start, so that a stale copy taken after the mark is
  // known to be older than what was accepted before it.
  acc.close_all();
  const size_t mark = acc.log.size();
  seen = mark;
  judging = true;
  r.run_us(seconds * 1000000);
  acc.close_all();
  // Per receiver and sender: accepted pairs strictly increase; every refused frame was not newer.
  std::map<std::pair<size_t, uint8_t>, Pair> last;
  std::map<std::pair<size_t, uint8_t>, std::map<Pair, int>> deliveries;
  uint64_t out_of_order_accepts = 0, newer_refused = 0, accepted = 0, refused = 0, repeats_delivered = 0;
  for (size_t i = 0; i < acc.log.size(); ++i) {
    const Taken& t = acc.log[i];
    const auto key = std::make_pair(t.endpoint, t.h.sender);
    const Pair p{t.h.epoch, t.h.counter};
    if (i < mark) {  // before the table was in: only what was accepted counts, as history
      ++deliveries[key][p];
      if (t.accepted && (last.count(key) == 0 || last[key] < p)) last[key] = p;
      continue;
    }
    if (++deliveries[key][p] > 1) ++repeats_delivered;
    auto it = last.find(key);
    if (t.accepted) {
      ++accepted;
      if (it != last.end() && p <= it->second) ++out_of_order_accepts;
      last[key] = p;
    } else {
      ++refused;
      if (it == last.end() || it->second < p) {  // an authentic newer frame must not be refused
        ++newer_refused;
        MESSAGE("refused newer: ep " << t.endpoint << " sender " << int(t.h.sender) << " kind " << int(t.h.kind) << " "
                                     << t.h.epoch << "/" << t.h.counter << " last "
                                     << (it == last.end() ? 0u : it->second.epoch) << "/"
                                     << (it == last.end() ? 0u : it->second.counter));
      }
    }
  }
  uint64_t counted = r.coord().stat(proto::Stat::radio_replayed);
  for (size_t md = 0; md < r.modules(); ++md) counted += r.module(md).stat(proto::Stat::radio_replayed);
  counted -= counted_before;
  figure("frames accepted whose (epoch, counter) was not newer than the last accepted", static_cast<double>(out_of_order_accepts),
         "frames", "0", out_of_order_accepts == 0, seconds);
  figure("device outputs or coordinator angles not equal to the newest accepted frame", static_cast<double>(stale_output + stale_angle),
         "samples", "0", stale_output + stale_angle == 0, seconds);
  figure("duplicates and overtaken frames refused and counted as radio_replayed", static_cast<double>(counted), "frames",
         "= refused deliveries", counted == refused, seconds);
  figure("copies of an already delivered frame", static_cast<double>(repeats_delivered), "frames", "<= counted",
         repeats_delivered <= counted, seconds);
  figure("duplicates made by the medium", static_cast<double>(r.bus().stats().duplicated), "frames", "(info)", true, seconds);
  figure("frames reordered by the medium", static_cast<double>(r.bus().stats().reordered), "frames", "(info)", true, seconds);
  CHECK(accepted > 1000);
  CHECK(checked > 1000);
  CHECK(r.bus().stats().duplicated > 100);
  CHECK(r.bus().stats().reordered > 100);
  CHECK(out_of_order_accepts == 0);
  CHECK(newer_refused == 0);
  CHECK(stale_output == 0);
  CHECK(stale_angle == 0);
  CHECK(counted == refused);
  CHECK(repeats_delivered <= counted);
}

namespace {

enum class Forgery { bit_flip, wrong_key, cut_tag, random_tag };

Bytes forge(const Bytes& valid, Forgery kind, Rng& rng, const proto::RadioHeader& h, const Bytes& body) {
  Bytes f = valid;
  switch (kind) {
    case Forgery::bit_flip: {
      const size_t bit = rng.below(static_cast<uint32_t>(8 * f.size()));
      f[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
      break;
    }
    case Forgery::wrong_key: {
      uint8_t key[16];
      for (uint8_t& b : key) b = rng.byte();
      uint8_t buf[256];
      size_t len = 0;
      REQUIRE(sg::radio_seal(h, body.data(), body.size(), key, buf, sizeof buf, &len) == Status::ok);
      f.assign(buf, buf + len);
      if (f == valid) f.back() ^= 1;  // the astronomically rare equal tag is still a forgery to refuse
      break;
    }
    case Forgery::cut_tag: f.resize(f.size() - 1 - rng.below(8)); break;
    case Forgery::random_tag:
      for (size_t k = f.size() - 8; k < f.size(); ++k) f[k] = rng.byte();
      if (f == valid) f.back() ^= 1;
      break;
  }
  return f;
}

}  // namespace

TEST_CASE("forged frames (flipped bit, wrong key, cut tag) are never accepted and never move the replay window") {
  const uint64_t n = trials(40000, 1000000);
  const sg::Identity id = sgtest::test_identity(0);
  Rng rng(seed_base() * 666);
  uint64_t forged_accepted = 0, state_changed = 0, valid_refused = 0;
  uint64_t by_kind[4] = {};
  // -- module side: forged coordinator commands
  sgtest::LoneModule dev;
  auto& [now_us, clock, pwm, enc, radio, store] = dev;
  sgtest::provision(store, 0);
  sg::Module mod(sg::ModuleConfig{}, clock, pwm, enc, radio, store);
  REQUIRE(mod.begin() == Status::ok);
  uint32_t counter = 1;
  proto::RadioControl arm;
  arm.op = proto::RadioOp::arm;
  arm.target = 0;
  radio.hear(sgtest::seal(arm, 9, counter++, 254, id));
  mod.poll();
  REQUIRE(mod.armed());
  // -- coordinator side: forged module reports
  sgtest::MemorySerial serial;
  SimStore cstore;
  sgtest::Alone cradio{sgtest::Alone::As::coordinator};
  sgtest::provision(cstore, 0);
  sg::Coordinator coord(sg::CoordinatorConfig{}, clock, cradio, serial, cstore);
  REQUIRE(coord.begin() == Status::ok);
  {
    const Bytes blob = sgtest::make_table(2, 0, {1000, 1000, 1000, 1000}, {});
    proto::TableBegin b;
    b.total_len = static_cast<uint32_t>(blob.size());
    b.hash = sg::crc32c(blob.data(), blob.size());
    sgtest::send_request(serial, b, 1);
    proto::TableChunk ch;
    ch.offset = 0;
    ch.data.size = static_cast<uint16_t>(blob.size());
    std::copy(blob.begin(), blob.end(), ch.data.data);
    sgtest::send_request(serial, ch, 2);
    proto::TableCommit cm;
    cm.hash = b.hash;
    sgtest::send_request(serial, cm, 3);
    coord.poll();
    coord.tick();
    REQUIRE(coord.module_count() == 2);
  }
  uint32_t rcounter = 1;
  for (uint64_t i = 0; i < n; ++i) {
    const Forgery kind = static_cast<Forgery>(rng.below(4));
    ++by_kind[static_cast<int>(kind)];
    proto::RadioHeader h;
    h.version = proto::kRadioVersion;
    h.network_id = id.network_id;
    uint8_t body[64];
    size_t blen = 0;
    // The genuine frame `sender` would send with `msg`, and a forgery of it of this trial's kind.
    auto genuine_and_forged = [&](const auto& msg, proto::RadioKind msg_kind, uint8_t sender, uint32_t epoch,
                                  uint32_t ctr) {
      h.kind = msg_kind;
      h.sender = sender;
      h.epoch = epoch;
      h.counter = ctr;
      REQUIRE(proto::encode(msg, body, sizeof body, &blen) == Status::ok);
      const Bytes valid = sgtest::seal(msg, epoch, ctr, sender, id);
      return std::make_pair(valid, forge(valid, kind, rng, h, Bytes(body, body + blen)));
    };
    if (i % 2 == 0) {
      proto::RadioCommand c;
      c.tick = static_cast<uint32_t>(i);
      c.period_us = 75000;
      c.state = 1;
      c.first = 0;
      c.cmp.size = 2;
      c.cmp.data[0] = static_cast<uint16_t>(rng.below(proto::kTop + 1));
      c.cmp.data[1] = static_cast<uint16_t>(rng.below(proto::kTop + 1));
      const auto [valid, f] = genuine_and_forged(c, proto::RadioKind::command, 254, 9, counter++);
      const uint32_t rx = mod.stat(proto::Stat::radio_rx);
      const uint16_t before[2] = {pwm.comparator(sg::Side::left), pwm.comparator(sg::Side::right)};
      radio.hear(f);
      mod.poll();
      if (mod.stat(proto::Stat::radio_rx) != rx) ++forged_accepted;
      if (pwm.comparator(sg::Side::left) != before[0] || pwm.comparator(sg::Side::right) != before[1] || !mod.armed()) ++state_changed;
      radio.hear(valid);  // the genuine frame with this very counter must still be accepted
      mod.poll();
      if (mod.stat(proto::Stat::radio_rx) != rx + 1 || pwm.comparator(sg::Side::left) != c.cmp.data[0] || pwm.comparator(sg::Side::right) != c.cmp.data[1])
        ++valid_refused;
    } else {
      proto::RadioReport rep;
      rep.tick = coord.tick_index();
      rep.angle_left = static_cast<uint16_t>(rng.next());
      rep.angle_right = static_cast<uint16_t>(rng.next());
      rep.status = 1;
      const auto [valid, f] = genuine_and_forged(rep, proto::RadioKind::report, 1, 4, rcounter++);
      const uint32_t rx = coord.stat(proto::Stat::radio_rx);
      const uint16_t a0 = coord.angle_counts(2), a1 = coord.angle_counts(3);
      cradio.hear(f);
      coord.poll();
      if (coord.stat(proto::Stat::radio_rx) != rx) ++forged_accepted;
      if (coord.angle_counts(2) != a0 || coord.angle_counts(3) != a1) ++state_changed;
      cradio.hear(valid);
      coord.poll();
      if (coord.stat(proto::Stat::radio_rx) != rx + 1 || coord.angle_counts(2) != rep.angle_left) ++valid_refused;
    }
  }
  const uint64_t rejected_counted = mod.stat(proto::Stat::radio_bad_tag) + mod.stat(proto::Stat::radio_malformed) +
                                    coord.stat(proto::Stat::radio_bad_tag) + coord.stat(proto::Stat::radio_malformed);
  figure("forged frames accepted (half to a module, half to the coordinator)", static_cast<double>(forged_accepted), "frames",
         "0", forged_accepted == 0, n);
  figure("forged frames that changed outputs, angles or arming", static_cast<double>(state_changed), "frames", "0",
         state_changed == 0, n);
  figure("genuine frames refused right after a forgery with the same counter", static_cast<double>(valid_refused), "frames",
         "0", valid_refused == 0, n);
  figure("forgeries counted as bad_tag or malformed", static_cast<double>(rejected_counted), "frames", "= forged",
         rejected_counted == n, n);
  figure("bit flips / wrong keys / cut tags / random tags", static_cast<double>(by_kind[0]), "flips", "(info)", true, n);
  figure("wrong-key forgeries", static_cast<double>(by_kind[1]), "frames", "(info)", true, n);
  figure("cut-tag forgeries", static_cast<double>(by_kind[2]), "frames", "(info)", true, n);
  CHECK(forged_accepted == 0);
  CHECK(state_changed == 0);
  CHECK(valid_refused == 0);
  CHECK(rejected_counted == n);
}
