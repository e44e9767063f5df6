// Command line of syncgraph-emu, parsed into world options plus the serial
// endpoint and faults scheduled at given ticks.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sg/sim/world.hpp"

namespace sg::sim {

enum class IoMode : uint8_t { none, stdio, pty, tcp };

struct ScheduledFault {
  uint64_t at_tick = 0;  ///< world tick count (0 = at start)
  proto::Fault fault = proto::Fault::cut_link;
  uint32_t target = 0;
  uint32_t value = 0;
};

struct EmuOptions {
  WorldOptions world{};
  IoMode io = IoMode::none;
  int tcp_port = 0;
  std::string tcp_bind = "127.0.0.1";  ///< --bind: the address the TCP server listens on
  std::vector<ScheduledFault> faults;
  bool help = false;
  bool version = false;
};

/// Parses argv. On error returns false and sets *error to a message naming
/// the offending option and value.
bool parse_emu_options(int argc, const char* const* argv, EmuOptions* out, std::string* error);
/// Fault by its schema name (cut_link, reboot_module, ...); false if unknown.
bool fault_from_name(const std::string& name, proto::Fault* f);
const char* emu_usage();

}  // namespace sg::sim
