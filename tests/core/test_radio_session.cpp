// RadioSession, the radio security both devices share: boot epochs, the
// restart rule for replay floors, floors on flash before a frame counts, the
// counter wrap, provisioning, and the counting of every refusal.
#include <doctest/doctest.h>

#include <memory>

#include "sg/radio_session.hpp"
#include "test_kit.hpp"

using namespace sgtest;
using sg::CoordinatorSession;
using sg::ModuleSession;
using sg::Status;
namespace proto = sg::proto;

namespace {

template <class Session>
struct Device {
  SimStore store;
  sg::StatCounters stats;
  std::unique_ptr<Session> s;

  explicit Device(uint8_t id = 2) {
    provision(store, id);
    boot();
  }
  /// A power cycle: a new session object over the same store.
  void boot(uint32_t first_counter = 0) {
    s = std::make_unique<Session>(store, stats);
    REQUIRE(s->load_identity() == Status::ok);
    REQUIRE(s->load_floors() == Status::ok);
    REQUIRE(s->start_boot_epoch(first_counter) == sg::BootEpoch::fresh);
  }
};

using Coord = Device<CoordinatorSession>;
using Mod = Device<ModuleSession>;

/// Opens, checks and accepts as the devices do; the status of the first refusal.
template <class Session>
Status receive(Session& rx, const Bytes& frame, size_t peer, bool* new_epoch = nullptr) {
  proto::RadioHeader h{};
  const uint8_t* body = nullptr;
  size_t len = 0;
  Status st = rx.open(frame.data(), frame.size(), &h, &body, &len);
  if (st != Status::ok) return st;
  st = rx.check(peer, h);
  if (st != Status::ok) return st;
  bool fresh = false;
  st = rx.accept(peer, h, &fresh);
  if (new_epoch != nullptr) *new_epoch = fresh;
  return st;
}

Bytes heartbeat(CoordinatorSession& tx) {
  proto::RadioHeartbeat hb;
  hb.tick = 1;
  uint8_t buf[proto::kMaxRadio];
  size_t len = 0;
  REQUIRE(tx.seal(hb, buf, sizeof buf, &len) == Status::ok);
  return Bytes(buf, buf + len);
}

Bytes report(ModuleSession& tx) {
  proto::RadioReport r;
  uint8_t buf[proto::kMaxRadio];
  size_t len = 0;
  REQUIRE(tx.seal(r, buf, sizeof buf, &len) == Status::ok);
  return Bytes(buf, buf + len);
}

}  // namespace

TEST_CASE("every boot starts a new epoch, persisted before the first frame") {
  Mod d;
  CHECK(d.s->epoch() == 1);
  CHECK(stored_u32(d.store, sg::StoreKey::boot_epoch) == 1);
  d.boot();
  CHECK(d.s->epoch() == 2);
  CHECK(stored_u32(d.store, sg::StoreKey::boot_epoch) == 2);
}

TEST_CASE("a restarted receiver refuses the epoch it had accepted, and trusts the sender's next one") {
  Coord coord;
  Mod mod;
  const Bytes first = heartbeat(*coord.s);
  const Bytes second = heartbeat(*coord.s);
  CHECK(receive(*mod.s, first, 0) == Status::ok);
  CHECK(mod.s->peer_floor(0) == coord.s->epoch());
  CHECK(stored_u32(mod.store, sg::StoreKey::peer_epoch) == coord.s->epoch());

  // After the module restarts, even a frame it has never seen of the epoch
  // it persisted is refused: that epoch may have been recorded in full.
  mod.boot();
  CHECK(receive(*mod.s, second, 0) == Status::replayed);
  CHECK(receive(*mod.s, first, 0) == Status::replayed);
  CHECK(mod.stats.get(proto::Stat::radio_replayed) == 2);

  // The coordinator's next epoch is heard, and reported as a new session.
  REQUIRE(coord.s->new_epoch() == Status::ok);
  bool new_epoch = true;
  CHECK(receive(*mod.s, heartbeat(*coord.s), 0, &new_epoch) == Status::ok);
  CHECK_FALSE(new_epoch);  // nothing was accepted since the restart: not a change of session
  REQUIRE(coord.s->new_epoch() == Status::ok);
  CHECK(receive(*mod.s, heartbeat(*coord.s), 0, &new_epoch) == Status::ok);
  CHECK(new_epoch);
}

TEST_CASE("a floor that cannot be stored refuses the frame and changes nothing") {
  Coord coord;
  Mod mod;
  const Bytes f = heartbeat(*coord.s);
  mod.store.set_fail_saves(true);
  CHECK(receive(*mod.s, f, 0) == Status::store_error);
  CHECK(mod.stats.get(proto::Stat::radio_malformed) == 1);
  CHECK(mod.stats.get(proto::Stat::radio_rx) == 0);
  CHECK(mod.s->peer_floor(0) == 0);
  mod.store.set_fail_saves(false);
  CHECK(receive(*mod.s, f, 0) == Status::ok);  // the same frame, now that it can be recorded
  CHECK(mod.stats.get(proto::Stat::radio_rx) == 1);
}

TEST_CASE("the coordinator keeps one floor per module, persisted in one record") {
  Coord coord;
  Mod m2(2);
  Mod m5(5);
  m5.boot();  // module 5 is at epoch 2, module 2 at epoch 1
  CHECK(receive(*coord.s, report(*m2.s), 2) == Status::ok);
  CHECK(receive(*coord.s, report(*m5.s), 5) == Status::ok);
  CHECK(coord.s->peer_floor(2) == 1);
  CHECK(coord.s->peer_floor(5) == 2);
  CHECK(coord.s->peer_floor(3) == 0);
  coord.boot();
  CHECK(coord.s->peer_floor(2) == 1);
  CHECK(coord.s->peer_floor(5) == 2);
  // module 2's recorded report is refused after the reboot; its next epoch is not
  const Bytes old = report(*m2.s);
  CHECK(receive(*coord.s, old, 2) == Status::replayed);
  m2.boot();
  CHECK(receive(*coord.s, report(*m2.s), 2) == Status::ok);
}

TEST_CASE("the counter wrap starts a new persisted epoch; if it cannot be stored the radio goes silent") {
  Mod d;
  d.boot(0xFFFFFFFEu);
  const uint32_t e = d.s->epoch();
  (void)report(*d.s);  // counter 0xFFFFFFFE
  (void)report(*d.s);  // counter 0xFFFFFFFF: the next frame needs a new epoch
  CHECK(d.s->epoch() == e + 1);
  CHECK(stored_u32(d.store, sg::StoreKey::boot_epoch) == e + 1);

  d.boot(0xFFFFFFFFu);
  d.store.set_fail_saves(true);
  (void)report(*d.s);
  CHECK_FALSE(d.s->epoch_persisted());
  CHECK_FALSE(d.s->sending());
  proto::RadioReport r;
  uint8_t buf[proto::kMaxRadio];
  size_t len = 0;
  CHECK(d.s->seal(r, buf, sizeof buf, &len) == Status::store_error);
}

TEST_CASE("a corrupt epoch record is not guessed over; a new network lets the count restart") {
  Coord d;
  put_record(d.store, sg::StoreKey::boot_epoch, {1, 2, 3});  // not a u32
  d.s = std::make_unique<CoordinatorSession>(d.store, d.stats);
  REQUIRE(d.s->load_identity() == Status::ok);
  REQUIRE(d.s->load_floors() == Status::ok);
  CHECK(d.s->start_boot_epoch(0) == sg::BootEpoch::record_corrupt);
  CHECK_FALSE(d.s->sending());
  CHECK(d.s->listening());

  // The same key again does not repair it (old recordings would verify) ...
  bool changed = true;
  REQUIRE(d.s->provision(test_identity(0), &changed) == Status::ok);
  CHECK_FALSE(changed);
  Bytes still{};
  REQUIRE(load_record(d.store, sg::StoreKey::boot_epoch, &still));
  CHECK(still == Bytes{1, 2, 3});
  // ... a new network does, from the next boot.
  sg::Identity other = test_identity(0);
  other.network_id = 0x7777;
  REQUIRE(d.s->provision(other, &changed) == Status::ok);
  CHECK(changed);
  CHECK(stored_u32(d.store, sg::StoreKey::boot_epoch) == 0);
  CHECK_FALSE(d.s->sending());
  d.s = std::make_unique<CoordinatorSession>(d.store, d.stats);
  REQUIRE(d.s->load_identity() == Status::ok);
  REQUIRE(d.s->load_floors() == Status::ok);
  CHECK(d.s->start_boot_epoch(0) == sg::BootEpoch::fresh);
  CHECK(d.s->sending());
}

TEST_CASE("forged and foreign frames are counted by kind and move no window") {
  Coord coord;
  Mod mod;
  Bytes f = heartbeat(*coord.s);
  Bytes forged = f;
  forged.back() ^= 1;  // the tag
  CHECK(receive(*mod.s, forged, 0) == Status::bad_tag);
  CHECK(mod.stats.get(proto::Stat::radio_bad_tag) == 1);
  Bytes foreign = f;
  foreign[2] ^= 1;  // network id
  CHECK(receive(*mod.s, foreign, 0) == Status::wrong_network);
  CHECK(mod.stats.get(proto::Stat::radio_malformed) == 1);
  CHECK(mod.s->peer_floor(0) == 0);
  CHECK(receive(*mod.s, f, 0) == Status::ok);
}
