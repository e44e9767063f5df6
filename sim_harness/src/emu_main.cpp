// syncgraph-emu: the firmware core (one coordinator, N modules) on simulated
// hardware, speaking the real serial protocol on stdin/stdout, a pty or a
// TCP socket on 127.0.0.1. stdout carries protocol bytes only (or, for --pty
// and --tcp, the one line naming the endpoint); diagnostics go to stderr.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "sg/sim/cli_options.hpp"
#include "sg/sim/fd_serial.hpp"
#include "sg/sim/world.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

uint64_t wall_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

struct Endpoint {
  int master = -1;  // pty master
  int slave = -1;   // kept open so the master never sees a hang-up between clients
  int listen = -1;  // tcp
  int client = -1;
};

bool open_pty(Endpoint* e) {
  e->master = posix_openpt(O_RDWR | O_NOCTTY);
  if (e->master < 0 || grantpt(e->master) != 0 || unlockpt(e->master) != 0) return false;
  const char* name = ptsname(e->master);
  if (name == nullptr) return false;
  e->slave = open(name, O_RDWR | O_NOCTTY);
  if (e->slave < 0) return false;
  termios t{};
  if (tcgetattr(e->slave, &t) == 0) {
    cfmakeraw(&t);  // bytes pass unchanged: no echo, no line editing, no CR/LF translation
    (void)tcsetattr(e->slave, TCSANOW, &t);
  }
  std::printf("%s\n", name);
  std::fflush(stdout);
  return true;
}

bool open_tcp(Endpoint* e, int port) {
  e->listen = socket(AF_INET, SOCK_STREAM, 0);
  if (e->listen < 0) return false;
  const int one = 1;
  (void)setsockopt(e->listen, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // never reachable from another machine
  if (bind(e->listen, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return false;
  if (listen(e->listen, 1) != 0) return false;
  socklen_t len = sizeof addr;
  if (getsockname(e->listen, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return false;
  std::printf("127.0.0.1:%d\n", ntohs(addr.sin_port));
  std::fflush(stdout);
  return true;
}

// Accepts a waiting TCP client; waits up to timeout_ms.
void accept_client(Endpoint* e, sg::sim::FdSerialLink* link, int timeout_ms) {
  pollfd p{e->listen, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) <= 0) return;
  const int c = accept(e->listen, nullptr, nullptr);
  if (c < 0) return;
  e->client = c;
  link->attach(c, c);
  std::fprintf(stderr, "syncgraph-emu: client connected\n");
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
  signal(SIGPIPE, SIG_IGN);
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);

  sg::sim::FdSerialLink link;
  link.set_backpressure(opt.world.lockstep);
  Endpoint ep;
  switch (opt.io) {
    case sg::sim::IoMode::stdio:
      link.attach(STDIN_FILENO, STDOUT_FILENO);
      break;
    case sg::sim::IoMode::pty:
      if (!open_pty(&ep)) {
        std::perror("syncgraph-emu: cannot open a pseudo-terminal");
        return 1;
      }
      link.attach(ep.master, ep.master);
      break;
    case sg::sim::IoMode::tcp:
      if (!open_tcp(&ep, opt.tcp_port)) {
        std::perror("syncgraph-emu: cannot listen on 127.0.0.1");
        return 1;
      }
      break;
    case sg::sim::IoMode::none:
      return 2;
  }

  sg::sim::World world(opt.world, link, &link);
  const sg::Status s = world.begin();
  if (s != sg::Status::ok) {
    std::fprintf(stderr, "syncgraph-emu: power-on failed: %s\n", sg::status_name(s));
    return 1;
  }
  std::sort(opt.faults.begin(), opt.faults.end(),
            [](const auto& a, const auto& b) { return a.at_tick < b.at_tick; });
  size_t next_fault = 0;
  auto run_faults = [&]() {
    while (next_fault < opt.faults.size() && opt.faults[next_fault].at_tick <= world.ticks_run()) {
      const auto& f = opt.faults[next_fault++];
      const sg::Status fs = world.fault(f.fault, f.target, f.value);
      if (fs != sg::Status::ok) std::fprintf(stderr, "syncgraph-emu: --fault refused: %s\n", sg::status_name(fs));
    }
  };
  run_faults();
  std::fprintf(stderr, "syncgraph-emu: %zu modules, seed %llu, %s plant, %s radio, %s clock, tick %u us, physics %u us\n",
               opt.world.modules, static_cast<unsigned long long>(opt.world.seed),
               opt.world.plant == sg::sim::PlantKind::ideal ? "ideal" : "realistic",
               opt.world.radio.ideal ? "ideal" : "realistic", opt.world.lockstep ? "lockstep" : "realtime",
               opt.world.tick_us, opt.world.physics_step_us);

  const bool tcp = opt.io == sg::sim::IoMode::tcp;
  uint64_t steps = 0;
  const uint64_t wall0 = wall_us();
  const uint64_t world0 = world.now_us();
  uint64_t behind_us = 0;  // realtime: time given up when the CPU could not keep up
  while (!g_stop) {
    if (tcp && !link.attached()) {
      accept_client(&ep, &link, opt.world.lockstep ? 200 : 0);
      if (opt.world.lockstep) continue;
    }
    // The host is gone: finish what it asked for (a piped script may close stdin right after a sim_step),
    // unless nobody can read the result any more.
    const bool busy = opt.world.lockstep && world.ticks_pending() > 0 && !link.output_failed();
    if (link.attached() && link.peer_closed() && !link.has_frame() && !busy) {
      if (!tcp) break;  // stdin closed: the host is gone
      link.detach();
      close(ep.client);
      ep.client = -1;
      std::fprintf(stderr, "syncgraph-emu: client disconnected\n");
      continue;
    }
    if (opt.world.lockstep) {
      if (world.send_due_acks()) continue;
      if (world.ticks_pending() > 0) {
        world.step();
        run_faults();
        if ((++steps & 63u) == 0 || link.pending_output() > 65536) link.pump(0);
        continue;
      }
      world.idle_poll();
      if (world.ticks_pending() > 0 || world.send_due_acks() || link.has_frame()) continue;
      link.pump(link.pending_output() == 0 ? 500 : 10);
    } else {
      const uint64_t target = world0 + (wall_us() - wall0) - behind_us;
      int budget = 200;
      while (world.now_us() < target && budget-- > 0) {
        world.step();
        run_faults();
      }
      if (world.now_us() + 100000 < target) behind_us += target - world.now_us();  // never spiral
      const uint64_t ahead = world.now_us() > target ? world.now_us() - target : 0;
      if (link.attached()) link.pump(static_cast<int>(std::min<uint64_t>(ahead / 1000, 5)));
      else usleep(static_cast<useconds_t>(std::min<uint64_t>(ahead, 5000)));
    }
  }
  link.drain_output();
  link.detach();
  return 0;
}
