// Radio channel, distributed mode chosen at run time: the peers links carry a
// module's frame to every other module (not itself) only once they are on,
// also while the coordinator is off the air; a module cut from the air
// reaches nobody; a channel built without them cannot turn them on.
#include <doctest/doctest.h>

#include "sg/sim/radio_channel.hpp"

using namespace sg::sim;
using sg::Status;

namespace {

size_t drain(sg::Radio& r) {
  uint8_t buf[RadioChannel::kMaxFrame];
  size_t len = 0, n = 0;
  while (r.receive(buf, sizeof buf, &len) == Status::ok) ++n;
  return n;
}

}  // namespace

TEST_CASE("peers on at run time: a module's frame reaches every other module, also with the coordinator off the air") {
  uint64_t now = 0;
  RadioParams p;
  p.ideal = true;
  p.module_broadcast = true;
  RadioChannel ch(3, p, AirParams{}, 1, &now);
  REQUIRE(ch.peers_on());
  REQUIRE(ch.set_peers_on(false));
  const uint8_t f[3] = {1, 2, 3};
  REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
  ch.deliver_due();
  CHECK(drain(ch.coordinator()) == 1);
  CHECK(drain(ch.module(1)) == 0);  // off: centralized needs only the coordinator
  CHECK(drain(ch.module(2)) == 0);

  REQUIRE(ch.set_peers_on(true));
  REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
  ch.deliver_due();
  CHECK(drain(ch.coordinator()) == 1);
  CHECK(drain(ch.module(0)) == 0);
  CHECK(drain(ch.module(1)) == 1);
  CHECK(drain(ch.module(2)) == 1);

  ch.set_coordinator_cut(true);
  REQUIRE(ch.module(1).send(f, sizeof f) == Status::ok);
  ch.deliver_due();
  CHECK(drain(ch.coordinator()) == 0);
  CHECK(drain(ch.module(0)) == 1);
  CHECK(drain(ch.module(2)) == 1);
  ch.set_coordinator_cut(false);

  ch.set_cut(2, true);  // module 2 off the air both ways
  REQUIRE(ch.module(2).send(f, sizeof f) == Status::ok);
  REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
  ch.deliver_due();
  CHECK(drain(ch.module(1)) == 1);  // module 0's only
  CHECK(drain(ch.module(2)) == 0);
}

TEST_CASE("a channel built without the peers links cannot turn them on") {
  uint64_t now = 0;
  RadioParams p;
  p.ideal = true;
  RadioChannel ch(2, p, AirParams{}, 1, &now);
  CHECK_FALSE(ch.set_peers_on(true));
  CHECK_FALSE(ch.peers_on());
  const uint8_t f[3] = {1, 2, 3};
  REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
  ch.deliver_due();
  CHECK(drain(ch.module(1)) == 0);
}
