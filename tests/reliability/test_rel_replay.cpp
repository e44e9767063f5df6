// Recorded frames replayed later, after a coordinator
// reboot, after a module reboot and after a power cut at every store write:
// none accepted, epochs strictly monotonic; the key never on air nor on the
// serial link.
#include <doctest/doctest.h>

#include <map>
#include <set>

#include "accept_log.hpp"

using namespace rel;

namespace {

/// Records every distinct frame on air, per direction, and the epochs each sender used in order.
struct Recorder {
  std::set<Bytes> down, up;
  std::map<uint8_t, std::vector<uint32_t>> epochs;  // sender -> epoch of every frame, in send order
  void attach(Rig& r) {
    r.bus().filter = [this](uint32_t dst, const RadioFrame& f) {
      Bytes b(f.data, f.data + f.len);
      const proto::RadioHeader h = peek_header(f.data, f.len);
      const bool fresh = dst == 0 ? up.insert(b).second : down.insert(b).second;
      if (fresh) epochs[h.sender].push_back(h.epoch);
      return false;
    };
  }
};

/// Replays every recording to its receivers; returns how many were accepted.
/// With `late` given, an accepted replay of a frame newer than everything
/// that receiver ever accepted from that sender (in any boot) is counted in
/// *late instead: the receiver never saw it, so for it this is a late first
/// delivery, which no receiver can tell from a live frame (SECURITY.md).
uint64_t replay_all(Rig& r, AcceptLog& acc, const Recorder& rec, uint64_t* late = nullptr) {
  const size_t before = acc.log.size();
  std::map<std::pair<size_t, uint8_t>, std::pair<uint32_t, uint32_t>> newest;
  for (size_t i = 0; i < before; ++i) {
    const Taken& t = acc.log[i];
    if (!t.accepted) continue;
    auto& n = newest[{t.endpoint, t.h.sender}];
    n = std::max(n, std::make_pair(t.h.epoch, t.h.counter));
  }
  for (const Bytes& f : rec.up) {
    acc.mark_injected(f);
    r.bus().inject(0, f.data(), f.size());
    r.coord().poll();  // drained one by one: the inbox is bounded
  }
  for (const Bytes& f : rec.down) {
    acc.mark_injected(f);
    for (size_t m = 0; m < r.modules(); ++m) {
      r.bus().inject(m + 1, f.data(), f.size());
      r.module(m).poll();
    }
  }
  acc.close_all();
  uint64_t accepted = 0;
  for (size_t i = before; i < acc.log.size(); ++i) {
    const Taken& t = acc.log[i];
    if (!t.injected || !t.accepted) continue;
    auto it = newest.find({t.endpoint, t.h.sender});
    if (late != nullptr && (it == newest.end() || it->second < std::make_pair(t.h.epoch, t.h.counter))) {
      ++*late;
    } else {
      ++accepted;
    }
  }
  return accepted;
}

void restart_host_side(Rig& r) {
  REQUIRE(r.push_table(complete_two_subgraph_table(r.modules(), 300.0f, 1000, r.opt.tick_us)) == Status::ok);
  REQUIRE(r.run_op(proto::RunOp::start) == Status::ok);
}

/// The host's restart when a power cut may strike during it: retried once after the reboot.
void restart_host_side_lenient(Rig& r) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    const Status t = r.push_table(complete_two_subgraph_table(r.modules(), 300.0f, 1000, r.opt.tick_us));
    const Status s = t == Status::ok || t == Status::busy ? r.run_op(proto::RunOp::start) : t;
    r.reboot_cut_devices();
    if (s == Status::ok) return;
  }
}

bool everyone_talks(Rig& r) {
  if (!r.all_armed()) return false;
  for (size_t n = 0; n < 2 * r.modules(); ++n)
    if (r.coord().node_flags(n) & proto::NodeFlag::missing) return false;
  return true;
}

uint64_t epoch_regressions(const Recorder& rec) {
  uint64_t bad = 0;
  for (const auto& [sender, ep] : rec.epochs)
    for (size_t i = 1; i < ep.size(); ++i)
      if (ep[i] < ep[i - 1]) ++bad;
  return bad;
}

}  // namespace

TEST_CASE("recordings replayed later, after a coordinator reboot and after a module reboot are all refused") {
  const uint64_t n = trials(3, 100);
  uint64_t accepted_later = 0, accepted_after_coord = 0, accepted_after_module = 0, accepted_after_both = 0;
  uint64_t recorded = 0, not_recovered = 0, regressions = 0;
  for (uint64_t trial = 0; trial < n; ++trial) {
    RigOptions o;
    o.seed = seed_base() * 7000 + trial;
    Rig r(o);
    Recorder rec;
    rec.attach(r);
    AcceptLog acc(r);
    r.bus().observer = &acc;
    r.on_step = [&] { acc.close_all(); };
    r.start_default();
    r.run_us(2000000);
    REQUIRE(everyone_talks(r));
    accepted_later += replay_all(r, acc, rec);

    REQUIRE(r.boot_coordinator() == Status::ok);
    accepted_after_coord += replay_all(r, acc, rec);  // before any live frame of the new session
    restart_host_side(r);
    r.bus().clear_inbox(0);
    r.coord().tick();  // the table is active: the attacker replays before any live report arrives
    accepted_after_coord += replay_all(r, acc, rec);
    r.run_us(100000);
    accepted_after_coord += replay_all(r, acc, rec);
    r.run_us(2000000);
    if (!everyone_talks(r)) ++not_recovered;

    const size_t k = static_cast<size_t>(trial % r.modules());
    REQUIRE(r.boot_module(k) == Status::ok);
    accepted_after_module += replay_all(r, acc, rec);
    r.run_us(2000000);
    if (!everyone_talks(r)) ++not_recovered;
    accepted_after_module += replay_all(r, acc, rec);

    REQUIRE(r.boot_coordinator() == Status::ok);
    for (size_t m = 0; m < r.modules(); ++m) REQUIRE(r.boot_module(m) == Status::ok);
    accepted_after_both += replay_all(r, acc, rec);
    restart_host_side(r);
    r.run_us(2500000);
    if (!everyone_talks(r)) ++not_recovered;
    accepted_after_both += replay_all(r, acc, rec);
    recorded += rec.up.size() + rec.down.size();
    regressions += epoch_regressions(rec);
  }
  figure("recorded frames replayed", static_cast<double>(recorded), "frames", "(info)", true, n);
  figure("replays accepted later in the same sessions", static_cast<double>(accepted_later), "frames", "0", accepted_later == 0, n);
  figure("replays accepted after a coordinator reboot", static_cast<double>(accepted_after_coord), "frames", "0",
         accepted_after_coord == 0, n);
  figure("replays accepted after a module reboot", static_cast<double>(accepted_after_module), "frames", "0",
         accepted_after_module == 0, n);
  figure("replays accepted after every device rebooted", static_cast<double>(accepted_after_both), "frames", "0",
         accepted_after_both == 0, n);
  figure("senders whose epoch on air went backwards", static_cast<double>(regressions), "frames", "0", regressions == 0, n);
  figure("reboots after which not every module was armed and heard again within 2 s", static_cast<double>(not_recovered),
         "reboots", "0", not_recovered == 0, n);
  CHECK(recorded > 0);
  CHECK(accepted_later == 0);
  CHECK(accepted_after_coord == 0);
  CHECK(accepted_after_module == 0);
  CHECK(accepted_after_both == 0);
  CHECK(regressions == 0);
  CHECK(not_recovered == 0);
}

TEST_CASE("a power cut at every store write never lets an epoch repeat or a recording through") {
  // First count the saves of the scenario, then run it once per save with the
  // power failing during that save (atomic store: the old record stays; torn
  // store: half a record is left, which must read as corrupt).
  auto scenario = [](PowerCutPlan* sc, uint64_t* accepted, uint64_t* regressions, uint64_t* dead_devices, uint64_t* first) {
    RigOptions o;
    o.modules = 3;
    o.seed = seed_base() * 77;
    Rig r(o, sc);
    Recorder rec;
    rec.attach(r);
    AcceptLog acc(r);
    r.bus().observer = &acc;
    r.on_step = [&] { acc.close_all(); };
    restart_host_side_lenient(r);
    r.run_us(1500000);
    *accepted += replay_all(r, acc, rec, first);
    (void)r.boot_coordinator();
    r.reboot_cut_devices();
    *accepted += replay_all(r, acc, rec, first);
    restart_host_side_lenient(r);
    r.run_us(1500000);
    (void)r.boot_module(0);
    r.reboot_cut_devices();
    *accepted += replay_all(r, acc, rec, first);
    r.run_us(1500000);
    (void)r.boot_coordinator();
    r.reboot_cut_devices();
    for (size_t m = 0; m < r.modules(); ++m) {
      (void)r.boot_module(m);
      r.reboot_cut_devices();
    }
    *accepted += replay_all(r, acc, rec, first);
    restart_host_side_lenient(r);
    r.run_us(2000000);
    *accepted += replay_all(r, acc, rec, first);
    *regressions += epoch_regressions(rec);
    if (!r.coord().provisioned() || !r.coord().epoch_persisted()) ++*dead_devices;
    for (size_t md = 0; md < r.modules(); ++md)
      if (!r.module(md).provisioned()) ++*dead_devices;
  };
  PowerCutPlan probe;
  uint64_t a = 0, g = 0, d = 0, fc = 0;
  scenario(&probe, &a, &g, &d, &fc);
  const uint64_t writes = probe.saves;
  REQUIRE(writes > 10);
  REQUIRE(a == 0);
  uint64_t accepted = 0, regressions = 0, dead = 0, cuts = 0, first = 0;
  const uint64_t stride = full_campaign() ? 1 : 4;  // small run: every 4th write, both store kinds
  for (int torn = 0; torn < 2; ++torn) {
    for (uint64_t k = 0; k < writes; k += stride) {
      PowerCutPlan sc;
      sc.cut_at = k;
      sc.torn = torn == 1;
      scenario(&sc, &accepted, &regressions, &dead, torn == 1 ? &first : nullptr);  // atomic: every replay counts
      ++cuts;
    }
  }
  figure("store writes in the power-cut scenario", static_cast<double>(writes), "writes", "(info)", true, cuts);
  figure("power cuts injected (atomic and torn store, one per run)", static_cast<double>(cuts), "runs", "(info)", true, cuts);
  figure("replays accepted across all power-cut runs (atomic store: all; torn: all but late first deliveries)", static_cast<double>(accepted), "frames", "0", accepted == 0, cuts);
  figure("epochs on air that went backwards across all power-cut runs", static_cast<double>(regressions), "frames", "0",
         regressions == 0, cuts);
  figure("late first deliveries: recorded frames the receiver never got, newer than all it accepted (torn store only)",
         static_cast<double>(first), "frames", "(info; see SECURITY.md)", true, cuts);
  figure("devices left with the radio off after a torn record (safe default, needs re-provisioning)",
         static_cast<double>(dead), "devices", "(info)", true, cuts);
  CHECK(accepted == 0);
  CHECK(regressions == 0);
}

TEST_CASE("the key goes in over serial only; never on air, never in anything the devices write") {
  RigOptions o;
  o.seed = seed_base() * 71;
  Rig r(o);
  Recorder rec;
  rec.attach(r);
  Bytes serial_out;
  // provision the coordinator over serial with its (same) key, ask everything that answers with data
  proto::Provision p;
  p.device_id = 0;
  const sg::Identity id = sgtest::test_identity(0);
  p.network_id = id.network_id;
  std::copy(id.key, id.key + 16, p.key);
  REQUIRE(r.request(p) == Status::ok);
  r.start_default();
  r.run_us(1500000);
  proto::Hello h;
  h.protocol_version = proto::kProtocolVersion;
  h.fingerprint = proto::kFingerprint;
  sgtest::send_request(r.serial, h, 900);
  sgtest::send_request(r.serial, proto::GetStats{}, 901);
  proto::TableRead tr;
  tr.offset = 0;
  tr.max_len = 1024;
  sgtest::send_request(r.serial, tr, 902);
  r.run_us(200000);
  serial_out = r.serial.out;
  auto contains = [](const Bytes& hay, const uint8_t* needle, size_t n) {
    return std::search(hay.begin(), hay.end(), needle, needle + n) != hay.end();
  };
  uint64_t on_air = 0;
  for (const std::set<Bytes>* s : {&rec.down, &rec.up})
    for (const Bytes& f : *s)
      if (contains(f, id.key, 8) || contains(f, id.key + 8, 8)) ++on_air;
  const bool on_serial = contains(serial_out, id.key, 8) || contains(serial_out, id.key + 8, 8);
  figure("radio frames containing either half of the key", static_cast<double>(on_air), "frames", "0", on_air == 0,
         rec.down.size() + rec.up.size());
  figure("serial output containing either half of the key", on_serial ? 1 : 0, "", "0", !on_serial, 1);
  CHECK(rec.down.size() + rec.up.size() > 100);
  CHECK(serial_out.size() > 1000);
  CHECK(on_air == 0);
  CHECK_FALSE(on_serial);
}
