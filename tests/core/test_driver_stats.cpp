// The radio driver's own counters reach the host in the stats reply: frames a
// full receive ring dropped before the core saw them are counted, not lost
// silently.
#include <doctest/doctest.h>

#include "sg/coordinator.hpp"
#include "sg/sim/world.hpp"
#include "test_kit.hpp"

using namespace sgtest;
namespace proto = sg::proto;
using sg::Status;

TEST_CASE("frames a full receive queue dropped appear as radio_rx_overflow in the stats reply") {
  sg::sim::WorldOptions o = rig_options(1);
  o.radio.inbox_frames = 8;
  MemorySerial serial;
  sg::sim::World w(o, serial, nullptr);
  REQUIRE(w.begin() == Status::ok);

  // Thirteen frames into the coordinator's inbox of eight, before it polls.
  const Bytes junk(20, 0x5A);
  for (int i = 0; i < 13; ++i) w.radio().inject(0, junk.data(), junk.size());
  CHECK(w.radio().inbox_overflow(0) == 5);

  drain_frames(serial);
  send_request(serial, proto::Hello{proto::kProtocolVersion, proto::kFingerprint}, 1);
  send_request(serial, proto::GetStats{}, 2);
  w.coordinator().poll();
  proto::Stats st{};
  bool got = false;
  for (const OutFrame& f : drain_frames(serial)) {
    if (f.seq != 2 || f.msg_id != proto::Stats::kId) continue;
    REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &st) == Status::ok);
    got = true;
  }
  REQUIRE(got);
  REQUIRE(st.counters.size == proto::kStatCount);
  CHECK(st.counters.data[static_cast<size_t>(proto::Stat::radio_rx_overflow)] == 5);
  CHECK(st.counters.data[static_cast<size_t>(proto::Stat::radio_tx_failed)] == 0);
}
