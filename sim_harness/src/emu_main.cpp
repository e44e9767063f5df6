// syncgraph-emu: the firmware core (one coordinator, N modules) on simulated
// hardware, speaking the real serial protocol on stdin/stdout, a pty or a
// TCP socket (127.0.0.1 unless --bind says otherwise). stdout carries
// protocol bytes only (or, for --pty and --tcp, the one line naming the
// endpoint); diagnostics go to stderr. main() parses the options and wires
// the world, the endpoint and the scheduler together.
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "sg/sim/cli_options.hpp"
#include "sg/sim/endpoint.hpp"
#include "sg/sim/fd_serial.hpp"
#include "sg/sim/scheduler.hpp"
#include "sg/sim/world.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

class MonotonicClock final : public sg::sim::WallClock {
 public:
  uint64_t now_us() override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
  }
};

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a wait in poll() ends at once when a stop signal arrives
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

}  // namespace

int main(int argc, char** argv) {
  sg::sim::EmuOptions opt;
  std::string error;
  if (!sg::sim::parse_emu_options(argc, argv, &opt, &error)) {
    std::fprintf(stderr, "syncgraph-emu: %s\n%s", error.c_str(), sg::sim::emu_usage());
    return 2;
  }
  if (opt.help) {
    std::fprintf(stderr, "%s", sg::sim::emu_usage());
    return 0;
  }
  if (opt.version) {
    std::fprintf(stderr, "syncgraph-emu 0.1 (protocol %u, fingerprint 0x%08X)\n",
                 static_cast<unsigned>(sg::proto::kProtocolVersion), static_cast<unsigned>(sg::proto::kFingerprint));
    return 0;
  }
  install_stop_handlers();

  sg::sim::FdSerialLink link;
  // A TCP client that stops reading holds the one slot others wait for: let
  // it go soon. A stdio or pty host is the only one; lockstep waits for it
  // longer, realtime never (its telemetry is dropped instead).
  if (opt.io == sg::sim::IoMode::tcp) {
    link.set_unread_timeout_us(sg::sim::FdSerialLink::kTcpUnreadTimeoutUs);
  } else if (opt.world.lockstep) {
    link.set_unread_timeout_us(sg::sim::FdSerialLink::kLockstepUnreadTimeoutUs);
  }
  sg::sim::Endpoint endpoint(link);
  std::string name;
  switch (opt.io) {
    case sg::sim::IoMode::stdio:
      endpoint.open_stdio();
      break;
    case sg::sim::IoMode::pty:
      if (!endpoint.open_pty(&name)) {
        std::perror("syncgraph-emu: cannot open a pseudo-terminal");
        return 1;
      }
      break;
    case sg::sim::IoMode::tcp:
      if (!endpoint.open_tcp(opt.tcp_bind, opt.tcp_port, &name, &error)) {
        std::fprintf(stderr, "syncgraph-emu: %s\n", error.c_str());
        return 1;
      }
      if (opt.tcp_bind != "127.0.0.1") {
        std::fprintf(stderr, "syncgraph-emu: warning: listening on %s, reachable beyond this machine\n",
                     name.c_str());
      }
      break;
    case sg::sim::IoMode::none:
      return 2;
  }
  if (!name.empty()) {
    std::printf("%s\n", name.c_str());
    std::fflush(stdout);
  }

  sg::sim::World world(opt.world, link, &link);
  const sg::Status s = world.begin();
  if (s != sg::Status::ok) {
    std::fprintf(stderr, "syncgraph-emu: power-on failed: %s\n", sg::status_name(s));
    return 1;
  }
  sg::sim::WorldTarget target(world);
  MonotonicClock clock;
  sg::sim::Scheduler scheduler(target, endpoint, clock, opt.world.lockstep, opt.faults);
  scheduler.start();
  // The first diagnostic once powered on: the host reads the module count from
  // its start ("syncgraph-emu: N modules,"), so that line keeps that form.
  std::fprintf(stderr, "syncgraph-emu: %zu modules, seed %llu, %s plant, %s radio, %s clock, tick %u us, physics %u us\n",
               opt.world.modules, static_cast<unsigned long long>(opt.world.seed),
               opt.world.plant == sg::sim::PlantKind::ideal ? "ideal" : "realistic",
               opt.world.radio.ideal ? "ideal" : "realistic", opt.world.lockstep ? "lockstep" : "realtime",
               opt.world.tick_us, opt.world.physics_step_us);
  scheduler.run(&g_stop);
  // Bounded, so a stop signal ends the process well within a second even
  // when the host has stopped reading.
  link.drain_output(300);
  if (link.dropped_telemetry() > 0 || link.overlong_runs() > 0) {
    std::fprintf(stderr,
                 "syncgraph-emu: %llu telemetry frames dropped for a slow reader, %llu over-long input runs dropped\n",
                 static_cast<unsigned long long>(link.dropped_telemetry()),
                 static_cast<unsigned long long>(link.overlong_runs()));
  }
  return 0;
}
