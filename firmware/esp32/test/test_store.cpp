// NVS store: round trips, and that a power cut at any byte of a save leaves
// either the previous or the new value, never anything else.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "fake_idf.hpp"
#include "sg_esp/store_nvs.hpp"

using namespace sg::esp;

namespace {

std::vector<uint8_t> value(size_t len, uint8_t seed) {
  std::vector<uint8_t> v(len);
  for (size_t i = 0; i < len; ++i) v[i] = static_cast<uint8_t>(seed * 31 + i * 7);
  return v;
}

// A fresh Store object over whatever the fake flash holds: a reboot.
struct Boot {
  StoreHandle h = nullptr;
  Boot() { REQUIRE(store_create(StoreConfig{}, &h) == ESP_OK); }
  ~Boot() { CHECK(store_delete(h) == ESP_OK); }
  sg::Store& s() { return store_interface(h); }
  sg::Status load(sg::StoreKey k, std::vector<uint8_t>* out) {
    out->assign(kStoreMaxRecord, 0);
    size_t len = 0;
    const sg::Status st = s().load(k, out->data(), out->size(), &len);
    out->resize(st == sg::Status::ok ? len : 0);
    return st;
  }
};

void power_on() {
  sgfake::world().powered = true;
  sgfake::world().write_budget = -1;
}

}  // namespace

TEST_CASE("store: absent, round trip, overwrite alternates slots, limits") {
  sgfake::reset();
  Boot boot;
  std::vector<uint8_t> got;
  CHECK(boot.load(sg::StoreKey::identity, &got) == sg::Status::not_found);

  const auto a = value(19, 1);
  const auto b = value(2000, 2);
  REQUIRE(boot.s().save(sg::StoreKey::identity, a.data(), a.size()) == sg::Status::ok);
  REQUIRE(boot.load(sg::StoreKey::identity, &got) == sg::Status::ok);
  CHECK(got == a);
  REQUIRE(boot.s().save(sg::StoreKey::identity, b.data(), b.size()) == sg::Status::ok);
  REQUIRE(boot.load(sg::StoreKey::identity, &got) == sg::Status::ok);
  CHECK(got == b);
  // Both slots now hold a record, and keys stay within NVS's 15 characters.
  size_t slots = 0;
  for (auto& [key, blob] : sgfake::world().nvs) {
    CHECK(key.size() - key.find('/') - 1 <= 15);
    slots += key.rfind("syncgraph/r1", 0) == 0 ? 1 : 0;
  }
  CHECK(slots == 2);
  // Other keys are independent.
  CHECK(boot.load(sg::StoreKey::calibration, &got) == sg::Status::not_found);

  uint8_t small[4];
  size_t len = 0;
  CHECK(boot.s().load(sg::StoreKey::identity, small, sizeof small, &len) == sg::Status::buffer_too_small);
  const auto huge = value(kStoreMaxRecord + 1, 3);
  CHECK(boot.s().save(sg::StoreKey::identity, huge.data(), huge.size()) == sg::Status::bad_length);
  REQUIRE(boot.load(sg::StoreKey::identity, &got) == sg::Status::ok);
  CHECK(got == b);
  // Empty records are records too.
  REQUIRE(boot.s().save(sg::StoreKey::estop, nullptr, 0) == sg::Status::ok);
  CHECK(boot.load(sg::StoreKey::estop, &got) == sg::Status::ok);
  CHECK(got.empty());
}

TEST_CASE("store: a power cut at every byte of a save leaves the old or the new value") {
  // History: C (oldest) then A, so the save of B overwrites the slot holding C.
  const auto c = value(40, 5);
  const auto a = value(64, 6);
  const auto b = value(64, 7);
  const size_t save_bytes = kStoreHeaderBytes + b.size() + 1;  // blob bytes + the commit
  size_t saw_old = 0;
  size_t saw_new = 0;
  for (size_t budget = 0; budget <= save_bytes + 1; ++budget) {
    sgfake::reset();
    {
      Boot boot;
      REQUIRE(boot.s().save(sg::StoreKey::calibration, c.data(), c.size()) == sg::Status::ok);
      REQUIRE(boot.s().save(sg::StoreKey::calibration, a.data(), a.size()) == sg::Status::ok);
    }
    sg::Status saved = sg::Status::ok;
    {
      Boot boot;
      sgfake::world().write_budget = static_cast<long>(budget);
      saved = boot.s().save(sg::StoreKey::calibration, b.data(), b.size());
    }
    power_on();
    Boot after;
    std::vector<uint8_t> got;
    INFO("power cut after ", budget, " bytes");
    REQUIRE(after.load(sg::StoreKey::calibration, &got) == sg::Status::ok);
    const bool is_old = got == a;
    const bool is_new = got == b;
    CHECK((is_old || is_new));
    if (saved == sg::Status::ok) CHECK(is_new);
    saw_old += is_old ? 1 : 0;
    saw_new += is_new ? 1 : 0;
  }
  // The cut points covered both outcomes: the test exercised real tears.
  CHECK(saw_old > 10);
  CHECK(saw_new >= 1);
}

TEST_CASE("store: a save after a torn one still goes to the slot that is not current") {
  sgfake::reset();
  const auto a = value(30, 1);
  const auto b = value(30, 2);
  const auto d = value(30, 3);
  {
    Boot boot;
    REQUIRE(boot.s().save(sg::StoreKey::peer_epoch, a.data(), a.size()) == sg::Status::ok);
    sgfake::world().write_budget = 10;  // tear B
    CHECK(boot.s().save(sg::StoreKey::peer_epoch, b.data(), b.size()) == sg::Status::store_error);
  }
  power_on();
  Boot boot;
  std::vector<uint8_t> got;
  REQUIRE(boot.load(sg::StoreKey::peer_epoch, &got) == sg::Status::ok);
  CHECK(got == a);
  REQUIRE(boot.s().save(sg::StoreKey::peer_epoch, d.data(), d.size()) == sg::Status::ok);
  // Cut the next save immediately: D must survive (A's slot was the one rewritten).
  sgfake::world().write_budget = 0;
  CHECK(boot.s().save(sg::StoreKey::peer_epoch, a.data(), a.size()) == sg::Status::store_error);
  power_on();
  REQUIRE(boot.load(sg::StoreKey::peer_epoch, &got) == sg::Status::ok);
  CHECK(got == d);
}

TEST_CASE("store: corrupt slots are store_error, and sequence numbers compare across their wrap") {
  sgfake::reset();
  Boot boot;
  const auto a = value(12, 1);
  REQUIRE(boot.s().save(sg::StoreKey::boot_epoch, a.data(), a.size()) == sg::Status::ok);
  auto& flash = sgfake::world().nvs;
  std::vector<uint8_t>& slot_a = flash.at("syncgraph/r2a");
  slot_a.back() ^= 0x01;  // bit rot in the data
  std::vector<uint8_t> got;
  CHECK(boot.load(sg::StoreKey::boot_epoch, &got) == sg::Status::store_error);

  // Two valid slots with sequence 0xFFFFFFFF and 0: the wrapped 0 is newer.
  auto make = [](uint32_t seq, const std::vector<uint8_t>& data) {
    std::vector<uint8_t> r(kStoreHeaderBytes + data.size(), 0);
    const uint32_t magic = 0x31524753;
    for (int i = 0; i < 4; ++i) r[i] = static_cast<uint8_t>(magic >> (8 * i));
    for (int i = 0; i < 4; ++i) r[4 + i] = static_cast<uint8_t>(seq >> (8 * i));
    r[8] = static_cast<uint8_t>(data.size());
    r[9] = static_cast<uint8_t>(data.size() >> 8);
    std::copy(data.begin(), data.end(), r.begin() + kStoreHeaderBytes);
    const uint32_t crc = store_crc32c(r.data() + kStoreHeaderBytes, data.size(), store_crc32c(r.data() + 4, 8));
    for (int i = 0; i < 4; ++i) r[12 + i] = static_cast<uint8_t>(crc >> (8 * i));
    return r;
  };
  const auto older = value(12, 8);
  const auto newer = value(12, 9);
  flash["syncgraph/r2a"] = make(0xFFFFFFFFu, older);
  flash["syncgraph/r2b"] = make(0u, newer);
  REQUIRE(boot.load(sg::StoreKey::boot_epoch, &got) == sg::Status::ok);
  CHECK(got == newer);
}

TEST_CASE("store: CRC-32C matches the standard check value") {
  const char* digits = "123456789";
  CHECK(store_crc32c(reinterpret_cast<const uint8_t*>(digits), 9) == 0xE3069283u);
}
