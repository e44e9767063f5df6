// Command-line parsing: good options land in the world options, bad ones are
// refused with a message naming the option.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "sg/sim/cli_options.hpp"

using namespace sg::sim;

namespace {
bool parse(std::vector<const char*> args, EmuOptions* o, std::string* err) {
  args.insert(args.begin(), "syncgraph-emu");
  return parse_emu_options(static_cast<int>(args.size()), args.data(), o, err);
}
}  // namespace

TEST_CASE("a full command line is parsed") {
  EmuOptions o;
  std::string err;
  REQUIRE(parse({"--modules", "9", "--seed", "5", "--plant", "ideal", "--ideal-hz", "3.5", "--radio", "ideal",
                 "--clock", "realtime", "--tick-ms", "40", "--loss", "0.05", "--burst", "3", "--latency-us", "2000",
                 "--encoder", "quadrature:512", "--fault", "10:reboot_module:3", "--tcp", "0"},
                &o, &err));
  CHECK(o.world.modules == 9);
  CHECK(o.world.seed == 5);
  CHECK(o.world.plant == PlantKind::ideal);
  CHECK(o.world.ideal_hz == 3.5);
  CHECK(o.world.radio.ideal);
  CHECK_FALSE(o.world.lockstep);
  CHECK(o.world.tick_us == 40000);
  CHECK(o.world.radio.loss == 0.05);
  CHECK(o.world.radio.burst_len == 3);
  CHECK(o.world.radio.latency_us == 2000);
  CHECK(o.world.encoder.kind == EncoderKind::quadrature);
  CHECK(o.world.encoder.counts_per_rev == 512);
  REQUIRE(o.faults.size() == 1);
  CHECK(o.faults[0].at_tick == 10);
  CHECK(o.faults[0].fault == sg::proto::Fault::reboot_module);
  CHECK(o.io == IoMode::tcp);
}

TEST_CASE("bad values are refused with the option's name") {
  struct Case {
    std::vector<const char*> args;
    const char* names;
  };
  const Case cases[] = {
      {{"--modules", "65", "--stdio"}, "--modules"},
      {{"--modules", "0", "--stdio"}, "--modules"},
      {{"--modules", "9", "--tick-ms", "2", "--stdio"}, "--tick-ms"},
      {{"--modules", "9", "--loss", "1.5", "--stdio"}, "--loss"},
      {{"--modules", "9", "--plant", "quantum", "--stdio"}, "--plant"},
      {{"--modules", "9", "--fault", "1:melt:0", "--stdio"}, "--fault"},
      {{"--modules", "3", "--fault", "1:reboot_module:5", "--stdio"}, "--fault"},
      {{"--modules", "9", "--frobnicate", "--stdio"}, "--frobnicate"},
      {{"--modules", "9", "--stdio", "--pty"}, "--stdio"},
      {{"--modules", "9"}, "--stdio"},
      {{"--stdio"}, "--modules"},
      {{"--modules", "9", "--seed"}, "--seed"},
      {{"--modules", "9", "--bind", "0.0.0.0", "--stdio"}, "--bind"},
      {{"--modules", "9", "--tcp", "0", "--bind"}, "--bind"},
  };
  for (const Case& c : cases) {
    EmuOptions o;
    std::string err;
    CHECK_FALSE(parse(c.args, &o, &err));
    CHECK_MESSAGE(err.find(c.names) != std::string::npos, err);
  }
}

TEST_CASE("the TCP server binds to loopback unless --bind names another address") {
  EmuOptions o;
  std::string err;
  REQUIRE(parse({"--modules", "2", "--tcp", "0"}, &o, &err));
  CHECK(o.tcp_bind == "127.0.0.1");
  REQUIRE(parse({"--modules", "2", "--tcp", "5000", "--bind", "0.0.0.0"}, &o, &err));
  CHECK(o.tcp_bind == "0.0.0.0");
  CHECK(o.tcp_port == 5000);
}

TEST_CASE("--phy-mbps turns the airtime model on, with drifting clocks unless --clock-ppm says otherwise") {
  EmuOptions o;
  std::string err;
  REQUIRE(parse({"--modules", "3", "--stdio"}, &o, &err));
  CHECK_FALSE(o.world.air.enabled);
  CHECK(o.world.clock_drift_ppm == 0);
  REQUIRE(parse({"--modules", "3", "--phy-mbps", "5.5", "--stdio"}, &o, &err));
  CHECK(o.world.air.enabled);
  CHECK(o.world.air.phy == sg::proto::PhyRate::dsss_5m5);
  CHECK(o.world.clock_drift_ppm == 50);
  REQUIRE(parse({"--modules", "3", "--clock-ppm", "0", "--phy-mbps", "24", "--stdio"}, &o, &err));
  CHECK(o.world.air.phy == sg::proto::PhyRate::ofdm_24m);
  CHECK(o.world.clock_drift_ppm == 0);
  REQUIRE(parse({"--modules", "3", "--clock-ppm", "20", "--stdio"}, &o, &err));
  CHECK_FALSE(o.world.air.enabled);
  CHECK(o.world.clock_drift_ppm == 20);
  CHECK_FALSE(o.world.radio.module_broadcast);
  CHECK(o.world.synthetic_frames == 0);
  REQUIRE(parse({"--modules", "3", "--module-broadcast", "--synthetic-phase", "2:100", "--stdio"}, &o, &err));
  CHECK(o.world.radio.module_broadcast);
  CHECK(o.world.synthetic_frames == 2);
  CHECK(o.world.synthetic_bytes == 100);
  CHECK_FALSE(parse({"--modules", "3", "--synthetic-phase", "2:251", "--stdio"}, &o, &err));
  CHECK(err.find("--synthetic-phase") != std::string::npos);
}

TEST_CASE("bad airtime options are refused with the option named") {
  EmuOptions o;
  std::string err;
  CHECK_FALSE(parse({"--modules", "3", "--phy-mbps", "3", "--stdio"}, &o, &err));
  CHECK(err.find("--phy-mbps") != std::string::npos);
  CHECK_FALSE(parse({"--modules", "3", "--clock-ppm", "501", "--stdio"}, &o, &err));
  CHECK(err.find("--clock-ppm") != std::string::npos);
  CHECK_FALSE(parse({"--modules", "3", "--phy-mbps", "1", "--radio", "ideal", "--stdio"}, &o, &err));
  CHECK(err.find("--radio ideal") != std::string::npos);
}
