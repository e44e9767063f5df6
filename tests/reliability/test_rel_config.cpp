// Persistent config under power cuts. A power cut during each config
// save (calibration, estop latch, identity), on an atomic store (the HAL's
// contract) and on a torn one (outside it), and boots from blank or corrupt
// records: the device ends with the old or the new config, or with safe
// defaults (motors disabled, radio off where trust is lost) and a logged reason.
#include <doctest/doctest.h>

#include "rel_rig.hpp"

using namespace rel;

namespace {

struct Dev {
  uint64_t now_us = 1000000;
  sg::sim::SimClock clock{&now_us, 0, 0};
  sgtest::MemorySerial serial;
  sgtest::Alone radio{sgtest::Alone::As::coordinator};
  PowerCutPlan sc;
  SimStore store{&sc, -1};
  std::unique_ptr<sg::Coordinator> c;
  uint16_t seq = 1;
  Status boot() {
    store.set_powered(true);
    serial.out.clear();
    c = std::make_unique<sg::Coordinator>(sg::CoordinatorConfig{}, clock, radio, serial, store);
    return c->begin();
  }
  template <class M>
  Status request(const M& m) {
    sgtest::send_request(serial, m, seq++);
    c->poll();
    Status st = Status::timeout;
    for (const auto& f : sgtest::drain_frames(serial)) {
      if (f.msg_id == proto::Ack::kId) st = Status::ok;
      if (f.msg_id == proto::CalibData::kId) st = Status::ok;
      if (f.msg_id == proto::Nack::kId) {
        proto::Nack n;
        REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &n) == Status::ok);
        st = n.status;
      }
      if (f.msg_id == proto::Log::kId) {
        proto::Log lg;
        REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &lg) == Status::ok);
        logs.emplace_back(lg.text.data, lg.text.size);
      }
      if (f.msg_id == proto::CalibData::kId) {
        proto::CalibData d;
        REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &d) == Status::ok);
        last_c0 = d.valid ? d.c0 : -1.0f;
      }
    }
    return st;
  }
  std::vector<std::string> boot_logs() {
    std::vector<std::string> out;
    for (const auto& f : sgtest::drain_frames(serial)) {
      if (f.msg_id != proto::Log::kId) continue;
      proto::Log lg;
      REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &lg) == Status::ok);
      out.emplace_back(lg.text.data, lg.text.size);
    }
    return out;
  }
  float calib_c0() {
    proto::CalibGet g;
    g.node = 0;
    last_c0 = -2.0f;
    (void)request(g);
    return last_c0;
  }
  std::vector<std::string> logs;
  float last_c0 = -2.0f;
};

proto::CalibSet calib(float c0) {
  proto::CalibSet c;
  c.node = 0;
  c.c0 = c0;
  c.c1 = 0.002f;
  c.c2 = 0.0f;
  c.cmp_min = 500;
  c.cmp_max = 2000;
  return c;
}

}  // namespace

TEST_CASE("a power cut during a config save leaves the old or the new config, or safe defaults with a logged reason") {
  uint64_t runs = 0, kept_old_or_new = 0, safe_defaults = 0, bad = 0;
  for (int torn = 0; torn < 2; ++torn) {
    for (int what = 0; what < 3; ++what) {
      Dev d;
      d.sc.cut_at = UINT64_MAX;
      REQUIRE(sg::save_identity(d.store, sgtest::test_identity(0)) == Status::ok);
      REQUIRE(d.boot() == Status::ok);
      REQUIRE(d.request(calib(1.0f)) == Status::ok);
      d.sc.torn = torn == 1;
      d.sc.cut_at = d.sc.saves;  // the power fails during the next write: the save under test
      sg::Identity next = sgtest::test_identity(0);
      next.key[0] ^= 0x55;
      if (what == 0) {
        (void)d.request(calib(2.0f));
      } else if (what == 1) {
        proto::RunControl rc;
        rc.op = proto::RunOp::estop;
        (void)d.request(rc);
      } else {
        proto::Provision p;
        p.device_id = 0;
        p.network_id = next.network_id;
        std::copy(next.key, next.key + 16, p.key);
        (void)d.request(p);
      }
      REQUIRE(d.sc.cut_device == -1);
      (void)d.boot();  // power back
      const std::vector<std::string> logs = d.boot_logs();
      const bool motors_off = !d.c->running();
      bool ok_state = false, safe = false;
      if (what == 0) {
        const float c0 = d.calib_c0();
        ok_state = c0 == 1.0f || c0 == 2.0f;
        safe = c0 == -1.0f && !logs.empty();
      } else if (what == 1) {
        ok_state = true;  // latched or not latched are the old and the new state
        safe = d.c->estopped() && !logs.empty();
        if (torn == 1) ok_state = d.c->estopped();  // unreadable latch must read as latched
      } else {
        sg::Identity now;
        const Status li = sg::load_identity(d.store, &now);
        ok_state = li == Status::ok && d.c->provisioned();
        safe = !d.c->provisioned() && !logs.empty();
      }
      ++runs;
      if (!motors_off || !(ok_state || safe)) ++bad;
      if (ok_state) ++kept_old_or_new;
      else if (safe) ++safe_defaults;
    }
  }
  figure("power-cut runs (calibration, estop, identity x atomic, torn)", static_cast<double>(runs), "runs", "(info)", true, runs);
  figure("runs ending with the old or the new config", static_cast<double>(kept_old_or_new), "runs", "(info)", true, runs);
  figure("runs ending with safe defaults and a logged reason", static_cast<double>(safe_defaults), "runs", "(info)", true, runs);
  figure("runs ending in any other state, or with motors enabled", static_cast<double>(bad), "runs", "0", bad == 0, runs);
  CHECK(bad == 0);
  CHECK(kept_old_or_new > 0);
}

TEST_CASE("blank or corrupt records boot to safe defaults, motors disabled, reason logged") {
  Rng rng(seed_base() * 1414);
  const uint64_t n = trials(200, 5000);
  uint64_t unsafe = 0, unlogged = 0, module_unsafe = 0, module_unlogged = 0;
  const sg::StoreKey keys[] = {sg::StoreKey::identity, sg::StoreKey::boot_epoch, sg::StoreKey::peer_epoch,
                               sg::StoreKey::calibration, sg::StoreKey::estop, sg::StoreKey::module_epochs};
  for (uint64_t i = 0; i < n; ++i) {
    Dev d;
    d.sc.cut_at = UINT64_MAX;
    const bool blank = i % 10 == 0;
    if (!blank) {
      REQUIRE(sg::save_identity(d.store, sgtest::test_identity(0)) == Status::ok);
      REQUIRE(sg::save_u32(d.store, sg::StoreKey::boot_epoch, 7) == Status::ok);
      // corrupt one record: random length and bytes (a length the layout never has)
      const sg::StoreKey k = keys[rng.below(6)];
      Bytes junk(rng.below(3) == 0 ? 0 : 1 + rng.below(40));
      for (uint8_t& b : junk) b = rng.byte();
      if (junk.size() == 4 || junk.size() == 20) junk.push_back(1);  // never a well-formed record by chance
      sgtest::put_record(d.store, k, junk);
      const Status st = d.boot();
      const std::vector<std::string> logs = d.boot_logs();
      const bool trust_lost = k == sg::StoreKey::identity || k == sg::StoreKey::boot_epoch || k == sg::StoreKey::module_epochs;
      bool safe = !d.c->running();
      if (k == sg::StoreKey::estop) safe = safe && d.c->estopped();
      if (trust_lost) {
        proto::RunControl rc;
        rc.op = proto::RunOp::start;
        safe = safe && d.request(rc) != Status::ok;  // cannot drive anything
        d.radio.sent.clear();
        d.now_us += 100000;
        d.c->tick();
        safe = safe && d.radio.sent.empty();  // and says nothing on air
      }
      if (!safe) ++unsafe;
      if (k != sg::StoreKey::peer_epoch && ((st == Status::ok && k != sg::StoreKey::calibration) || logs.empty())) ++unlogged;
    } else {
      const Status st = d.boot();
      const std::vector<std::string> logs = d.boot_logs();
      if (st != Status::ok || d.c->provisioned() || d.c->running()) ++unsafe;
      proto::RunControl rc;
      rc.op = proto::RunOp::start;
      if (d.request(rc) != Status::not_provisioned) ++unsafe;
      if (logs.empty()) ++unlogged;
    }
    // the module with one corrupt record
    sgtest::LoneModule dev;
    auto& [now_us, clock, pwm, enc, radio, ms] = dev;
    sgtest::provision(ms, 1);
    const sg::StoreKey mk = keys[rng.below(5)];  // the module has no module_epochs record
    Bytes junk(1 + rng.below(30));
    for (uint8_t& b : junk) b = rng.byte();
    if (junk.size() == 4 || junk.size() == 20) junk.push_back(1);
    sgtest::put_record(ms, mk, junk);
    sg::Module m(sg::ModuleConfig{}, clock, pwm, enc, radio, ms);
    const Status st = m.begin();
    const bool latched_at_boot = m.estopped();  // an authentic arm may clear it afterwards: that is the host's call
    radio.hear(sgtest::seal(
        [] {
          proto::RadioControl c;
          c.op = proto::RadioOp::arm;
          c.target = 1;
          return c;
        }(),
        50, 1, 254, sgtest::test_identity(1)));
    m.poll();
    now_us += 20000;
    m.update();
    const bool legs_off = pwm.comparator(sg::Side::left) == 0 && pwm.comparator(sg::Side::right) == 0;
    const bool mod_trust_lost = mk == sg::StoreKey::identity || mk == sg::StoreKey::boot_epoch || mk == sg::StoreKey::peer_epoch;
    if (mk != sg::StoreKey::calibration) {
      if (!legs_off || (mod_trust_lost && (!radio.sent.empty() || m.armed()))) ++module_unsafe;
      if (mk == sg::StoreKey::estop && !latched_at_boot) ++module_unsafe;
      sgtest::MemorySerial link;
      m.on_serial(link);
      bool logged = false;
      for (const auto& f : sgtest::drain_frames(link)) logged = logged || f.msg_id == proto::Log::kId;
      if (st == Status::ok || !logged || m.boot_note()[0] == '\0') ++module_unlogged;
    }
  }
  figure("boots from blank or corrupt records", static_cast<double>(n), "boots", "(info)", true, n);
  figure("coordinator boots not in a safe default (running, radio on without trust, estop lost)", static_cast<double>(unsafe),
         "boots", "0", unsafe == 0, n);
  figure("coordinator boots with a corrupt or blank record and no log event", static_cast<double>(unlogged), "boots", "0",
         unlogged == 0, n);
  figure("module boots not in a safe default (legs on, radio on without trust, estop lost)", static_cast<double>(module_unsafe),
         "boots", "0", module_unsafe == 0, n);
  figure("module boots with a corrupt record and no boot note / log event", static_cast<double>(module_unlogged), "boots", "0",
         module_unlogged == 0, n);
  CHECK(unsafe == 0);
  CHECK(unlogged == 0);
  CHECK(module_unsafe == 0);
  CHECK(module_unlogged == 0);
}
