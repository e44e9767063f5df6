// The device end of the serial link, as both devices run it: a frame of
// another protocol version is answered (info for a hello, a bad_version nack
// for anything else) so a host of any version learns what it talks to, and a
// foreign hello locks every other request until a matching hello.
#include <doctest/doctest.h>

#include <memory>
#include <string>

#include "sg/bytes.hpp"
#include "sg/cobs.hpp"
#include "sg/coordinator.hpp"
#include "sg/crc32c.hpp"
#include "sg/module.hpp"
#include "test_kit.hpp"

using namespace sgtest;
using sg::Status;
namespace proto = sg::proto;

namespace {

/// A frame as a host of protocol `version` would write it: header, payload,
/// CRC-32C, COBS, delimiter (built here byte by byte, not with our encoder,
/// which only writes our own version).
Bytes foreign_frame(uint8_t version, uint8_t msg_id, uint16_t seq, const Bytes& payload) {
  Bytes body = {version, msg_id, static_cast<uint8_t>(seq), static_cast<uint8_t>(seq >> 8)};
  body.insert(body.end(), payload.begin(), payload.end());
  const uint32_t crc = sg::crc32c(body.data(), body.size());
  for (int i = 0; i < 4; ++i) body.push_back(static_cast<uint8_t>(crc >> (8 * i)));
  Bytes out(body.size() + body.size() / 254 + 2);
  size_t n = 0;
  REQUIRE(sg::cobs_encode(body.data(), body.size(), out.data(), out.size(), &n) == Status::ok);
  out.resize(n);
  out.push_back(0x00);
  return out;
}

/// A version-2 hello: the frozen layout (protocol_version u8, fingerprint u32).
Bytes v2_hello(uint16_t seq) {
  return foreign_frame(2, proto::Hello::kId, seq, {2, 0x78, 0x56, 0x34, 0x12});
}

void feed(MemorySerial& s, const Bytes& b) { s.in.insert(s.in.end(), b.begin(), b.end()); }

/// The only frame the device wrote with this seq.
OutFrame reply_with_seq(std::vector<OutFrame> frames, uint16_t seq) {
  const OutFrame* hit = nullptr;
  int n = 0;
  for (const OutFrame& f : frames) {
    if (f.seq == seq && f.msg_id != proto::Telemetry::kId && f.msg_id != proto::Log::kId) {
      hit = &f;
      ++n;
    }
  }
  REQUIRE(n == 1);
  return *hit;
}

proto::Nack as_nack(const OutFrame& f) {
  REQUIRE(f.msg_id == proto::Nack::kId);
  proto::Nack n;
  REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &n) == Status::ok);
  return n;
}

struct CoordRig : LoneCoordinator {
  std::unique_ptr<sg::Coordinator> coord;
  CoordRig() {
    provision(store, 0);
    coord = std::make_unique<sg::Coordinator>(sg::CoordinatorConfig{}, clock, radio, serial, store);
    REQUIRE(coord->begin() == Status::ok);
    (void)drain_frames(serial);
  }
  std::vector<OutFrame> serve() {
    coord->poll();
    return drain_frames(serial);
  }
};

struct ModuleRig : LoneModule {
  MemorySerial serial;  // a module's USB link, which LoneModule leaves out
  std::unique_ptr<sg::Module> mod;
  ModuleRig() {
    provision(store, 4);
    mod = std::make_unique<sg::Module>(sg::ModuleConfig{}, clock, pwm, enc, radio, store);
    REQUIRE(mod->begin() == Status::ok);
  }
  std::vector<OutFrame> serve() {
    mod->on_serial(serial);
    return drain_frames(serial);
  }
};

void check_info_of_this_version(const OutFrame& f) {
  REQUIRE(f.msg_id == proto::Info::kId);
  proto::Info info;
  REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &info) == Status::ok);
  CHECK(info.protocol_version == proto::kProtocolVersion);
  CHECK(info.fingerprint == proto::kFingerprint);
}

template <class Rig>
void check_foreign_version_is_answered(Rig& r) {
  // A version-2 hello gets info (frozen layout) with its seq, not silence.
  feed(r.serial, v2_hello(0x1234));
  check_info_of_this_version(reply_with_seq(r.serve(), 0x1234));

  // Then every request of ours is refused until a matching hello.
  send_request(r.serial, proto::GetStats{}, 7);
  CHECK(as_nack(reply_with_seq(r.serve(), 7)).status == Status::fingerprint_mismatch);

  // Any other version-2 frame is nacked with its own seq and bad_version.
  feed(r.serial, foreign_frame(2, proto::GetStats::kId, 0x0BAD, {}));
  const proto::Nack n = as_nack(reply_with_seq(r.serve(), 0x0BAD));
  CHECK(n.status == Status::bad_version);
  CHECK(n.reason.size > 0);

  // A matching hello unlocks.
  proto::Hello ok;
  ok.protocol_version = proto::kProtocolVersion;
  ok.fingerprint = proto::kFingerprint;
  send_request(r.serial, ok, 8);
  check_info_of_this_version(reply_with_seq(r.serve(), 8));
  send_request(r.serial, proto::GetStats{}, 9);
  CHECK(reply_with_seq(r.serve(), 9).msg_id == proto::Stats::kId);
}

}  // namespace

TEST_CASE("coordinator: a hello framed as protocol version 2 is answered with info, and locks the rest") {
  CoordRig r;
  check_foreign_version_is_answered(r);
  CHECK_FALSE(r.coord->fingerprint_locked());
  CHECK(r.coord->stat(proto::Stat::serial_errors) == 2);  // the two foreign frames are still counted
}

TEST_CASE("module: a hello framed as protocol version 2 is answered with info, and locks the rest") {
  ModuleRig r;
  check_foreign_version_is_answered(r);
  CHECK(r.mod->stat(proto::Stat::serial_errors) == 2);
}

TEST_CASE("a foreign frame whose CRC fails is not answered: its seq cannot be trusted") {
  CoordRig r;
  Bytes f = v2_hello(5);
  f[3] ^= 0x40;  // inside the COBS data: the CRC no longer holds
  feed(r.serial, f);
  CHECK(r.serve().empty());
  CHECK(r.coord->stat(proto::Stat::serial_errors) == 1);
  CHECK_FALSE(r.coord->fingerprint_locked());
}

TEST_CASE("a module nacks coordinator requests as unsupported, naming why") {
  ModuleRig r;
  proto::RunControl rc;
  rc.op = proto::RunOp::start;
  send_request(r.serial, rc, 3);
  const proto::Nack n = as_nack(reply_with_seq(r.serve(), 3));
  CHECK(n.status == Status::unsupported);
  CHECK(std::string(n.reason.data, n.reason.size) == "not supported by a module");
}
