// Radio channel, distributed mode: with module broadcast on, a module's frame
// reaches every other module (not itself) as well as the coordinator, also
// while the coordinator is off the air; a module cut from the air reaches nobody.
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

TEST_CASE("module broadcast: a module's frame reaches every other module, also with the coordinator off the air") {
  uint64_t now = 0;
  RadioParams p;
  p.ideal = true;
  RadioChannel ch(3, p, 1, &now);
  const uint8_t f[3] = {1, 2, 3};
  REQUIRE(ch.module(0).send(f, sizeof f) == Status::ok);
  ch.deliver_due();
  CHECK(drain(ch.coordinator()) == 1);
  CHECK(drain(ch.module(1)) == 0);  // off by default: centralized needs only the coordinator
  CHECK(drain(ch.module(2)) == 0);

  ch.set_module_broadcast(true);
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
