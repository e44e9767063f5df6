#include "sg/sim/cli_options.hpp"

#include "sg/sim/airtime.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace sg::sim {
namespace {

struct Names {
  const char* name;
  proto::Fault fault;
};
constexpr Names kFaults[] = {
    {"cut_link", proto::Fault::cut_link},
    {"restore_link", proto::Fault::restore_link},
    {"stall_coordinator", proto::Fault::stall_coordinator},
    {"corrupt_serial", proto::Fault::corrupt_serial},
    {"reboot_module", proto::Fault::reboot_module},
    {"reboot_coordinator", proto::Fault::reboot_coordinator},
    {"encoder_off", proto::Fault::encoder_off},
    {"encoder_stuck", proto::Fault::encoder_stuck},
    {"encoder_garbage", proto::Fault::encoder_garbage},
    {"encoder_ok", proto::Fault::encoder_ok},
    {"kill_coordinator", proto::Fault::kill_coordinator},
};

bool parse_double(const char* s, double lo, double hi, double* out) {
  if (s == nullptr || *s == 0) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (errno != 0 || *end != 0 || !std::isfinite(v) || v < lo || v > hi) return false;
  *out = v;
  return true;
}

bool parse_u64(const char* s, uint64_t lo, uint64_t hi, uint64_t* out) {
  if (s == nullptr || *s == 0 || *s == '-') return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s, &end, 0);
  if (errno != 0 || *end != 0 || v < lo || v > hi) return false;
  *out = v;
  return true;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (;;) {
    const size_t p = s.find(sep, start);
    parts.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) return parts;
    start = p + 1;
  }
}

}  // namespace

bool fault_from_name(const std::string& name, proto::Fault* f) {
  for (const Names& n : kFaults) {
    if (name == n.name) {
      *f = n.fault;
      return true;
    }
  }
  return false;
}

const char* emu_usage() {
  return "usage: syncgraph-emu --modules N [options] (--stdio | --pty | --tcp PORT)\n"
         "  --seed S                 random seed (default 1): same seed + options + requests = same telemetry\n"
         "  --plant realistic|ideal  DC-motor legs (default) or exact 2*pi*F*cmp/TOP legs\n"
         "  --ideal-hz F             ideal plant: leg rev/s at cmp = TOP (default 4)\n"
         "  --radio realistic|ideal  lossy ESP-NOW-like channel (default) or instant, lossless, tick-sampled\n"
         "  --clock lockstep|realtime  time advances by sim_step requests (default) or with the wall clock\n"
         "  --tick-ms T              power-on control tick (default 75)\n"
         "  --physics-us H           physics step (default 1000)\n"
         "  --loss P --burst LEN --latency-us US --jitter-us US --duplicate P --reorder P   radio model\n"
         "  --report-us US           module report period (default 15000)\n"
         "  --encoder abs12|quadrature[:CPR]|ideal   leg encoder (default abs12; quadrature 1024)\n"
         "  --encoder-noise RAD      encoder noise standard deviation\n"
         "  --spread-scale X         multiply the per-leg parameter spread (0 = identical legs)\n"
         "  --initial-angles random|zero  legs' angles at power-on (default random, seeded)\n"
         "  --floor                  floor contact: stance-arc load on every leg\n"
         "  --backbone NM            torsion spring between neighbouring modules' same-side legs\n"
         "  --clock-offset-us US     devices power on at random clock offsets up to US (default 20000)\n"
         "  --phy-mbps R             airtime model on: ESP-NOW frames at R Mbit/s (1, 2, 5.5, 11 DSSS;\n"
         "                           6, 9, 12, 18, 24, 36, 48, 54 OFDM) on one shared channel with carrier\n"
         "                           sense, random backoff and collisions (default off: no airtime)\n"
         "  --clock-ppm P            device clocks run fast or slow by up to P ppm, drawn per device\n"
         "                           (0..500; default 50 with --phy-mbps, else 0)\n"
         "  --module-broadcast       a module's frames reach every other module too, not only the coordinator\n"
         "  --synthetic-phase F:B    each module also broadcasts F frames of B bytes every tick of its own\n"
         "                           clock, at a random phase (stands in for coordinator-free traffic)\n"
         "  --law float|fixed        the coordinator's law: float (default) or the integer law of FPU-less chips\n"
         "  --law-compare            also run the other law each tick; stats count ticks and the largest difference\n"
         "  --mode centralized|distributed  the mode a start enters (default centralized; the host can change it)\n"
         "  --fault TICK:NAME:TARGET[:VALUE]  inject a fault (schema fault name) when TICK ticks have run\n"
         "  --stdio                  serial protocol on stdin/stdout (diagnostics on stderr)\n"
         "  --pty                    open a pseudo-terminal and print its path on stdout\n"
         "  --tcp PORT               listen on 127.0.0.1:PORT (0 = any free port, printed on stdout);\n"
         "                           one client at a time, a second one is refused with a log frame\n"
         "  --bind ADDR              --tcp: listen on this IPv4 address instead of 127.0.0.1\n";
}

bool parse_emu_options(int argc, const char* const* argv, EmuOptions* out, std::string* error) {
  EmuOptions o;
  bool have_modules = false;
  bool bind_given = false;
  bool clock_ppm_given = false;
  double spread_scale = 1.0;
  auto fail = [&](const std::string& msg) {
    *error = msg;
    return false;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    auto need = [&](const char* what) -> bool {
      if (v == nullptr) {
        *error = a + " needs " + what;
        return false;
      }
      ++i;
      return true;
    };
    auto bad = [&](const char* range) { return fail(a + ": bad value '" + (v ? v : "") + "', expected " + range); };
    uint64_t u = 0;
    double d = 0;
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--version") {
      o.version = true;
    } else if (a == "--modules") {
      if (!need("a count")) return false;
      if (!parse_u64(v, 1, proto::kMaxModules, &u)) return bad("1..64");
      o.world.modules = u;
      have_modules = true;
    } else if (a == "--seed") {
      if (!need("a number")) return false;
      if (!parse_u64(v, 0, UINT64_MAX, &u)) return bad("an unsigned integer");
      o.world.seed = u;
    } else if (a == "--plant") {
      if (!need("realistic or ideal")) return false;
      if (!std::strcmp(v, "realistic")) o.world.plant = PlantKind::realistic;
      else if (!std::strcmp(v, "ideal")) o.world.plant = PlantKind::ideal;
      else return bad("realistic or ideal");
    } else if (a == "--ideal-hz") {
      if (!need("a frequency")) return false;
      if (!parse_double(v, 0.0, 1000.0, &d)) return bad("0..1000 Hz");
      o.world.ideal_hz = d;
    } else if (a == "--radio") {
      if (!need("realistic or ideal")) return false;
      if (!std::strcmp(v, "realistic")) o.world.radio.ideal = false;
      else if (!std::strcmp(v, "ideal")) o.world.radio.ideal = true;
      else return bad("realistic or ideal");
    } else if (a == "--clock") {
      if (!need("lockstep or realtime")) return false;
      if (!std::strcmp(v, "lockstep")) o.world.lockstep = true;
      else if (!std::strcmp(v, "realtime")) o.world.lockstep = false;
      else return bad("lockstep or realtime");
    } else if (a == "--tick-ms") {
      if (!need("milliseconds")) return false;
      if (!parse_double(v, proto::kTickMinUs / 1000.0, proto::kTickMaxUs / 1000.0, &d)) return bad("5..100 ms");
      o.world.tick_us = static_cast<uint32_t>(std::lround(d * 1000.0));
    } else if (a == "--physics-us") {
      if (!need("microseconds")) return false;
      if (!parse_u64(v, 10, 10000, &u)) return bad("10..10000 us");
      o.world.physics_step_us = static_cast<uint32_t>(u);
    } else if (a == "--loss") {
      if (!need("a probability")) return false;
      if (!parse_double(v, 0, 1, &d)) return bad("0..1");
      o.world.radio.loss = d;
    } else if (a == "--burst") {
      if (!need("a length")) return false;
      if (!parse_double(v, 1, 1e6, &d)) return bad(">= 1 frames");
      o.world.radio.burst_len = d;
    } else if (a == "--latency-us" || a == "--jitter-us") {
      if (!need("microseconds")) return false;
      if (!parse_u64(v, 0, 10000000, &u)) return bad("0..10000000 us");
      (a == "--latency-us" ? o.world.radio.latency_us : o.world.radio.jitter_us) = static_cast<uint32_t>(u);
    } else if (a == "--duplicate" || a == "--reorder") {
      if (!need("a probability")) return false;
      if (!parse_double(v, 0, 1, &d)) return bad("0..1");
      (a == "--duplicate" ? o.world.radio.duplicate : o.world.radio.reorder) = d;
    } else if (a == "--report-us") {
      if (!need("microseconds")) return false;
      if (!parse_u64(v, 1000, 1000000, &u)) return bad("1000..1000000 us");
      o.world.report_period_us = static_cast<uint32_t>(u);
    } else if (a == "--encoder") {
      if (!need("abs12, quadrature[:CPR] or ideal")) return false;
      const std::string s = v;
      o.world.encoder_given = true;
      if (s == "abs12") {
        o.world.encoder.kind = EncoderKind::absolute12;
      } else if (s == "ideal") {
        o.world.encoder.kind = EncoderKind::ideal;
      } else if (s.rfind("quadrature", 0) == 0) {
        o.world.encoder.kind = EncoderKind::quadrature;
        if (s.size() > 10) {
          if (s[10] != ':' || !parse_u64(s.c_str() + 11, 4, 1u << 24, &u)) return bad("quadrature:CPR, CPR 4..16777216");
          o.world.encoder.counts_per_rev = static_cast<uint32_t>(u);
        }
      } else {
        return bad("abs12, quadrature[:CPR] or ideal");
      }
    } else if (a == "--encoder-noise") {
      if (!need("radians")) return false;
      if (!parse_double(v, 0, 10, &d)) return bad("0..10 rad");
      o.world.encoder.noise_rad = d;
    } else if (a == "--spread-scale") {
      if (!need("a factor")) return false;
      if (!parse_double(v, 0, 10, &d)) return bad("0..10");
      spread_scale = d;
    } else if (a == "--initial-angles") {
      if (!need("random or zero")) return false;
      if (!std::strcmp(v, "random")) o.world.random_initial_angles = true;
      else if (!std::strcmp(v, "zero")) o.world.random_initial_angles = false;
      else return bad("random or zero");
    } else if (a == "--law") {
      if (!need("float or fixed")) return false;
      if (!std::strcmp(v, "float")) o.world.law = LawArithmetic::float32;
      else if (!std::strcmp(v, "fixed")) o.world.law = LawArithmetic::fixed_q14;
      else return bad("float or fixed");
    } else if (a == "--law-compare") {
      o.world.compare_laws = true;
    } else if (a == "--mode") {
      if (!need("centralized or distributed")) return false;
      if (!std::strcmp(v, "centralized")) o.world.start_mode = proto::NetMode::centralized;
      else if (!std::strcmp(v, "distributed")) o.world.start_mode = proto::NetMode::distributed;
      else return bad("centralized or distributed");
    } else if (a == "--floor") {
      o.world.floor.enabled = true;
    } else if (a == "--backbone") {
      if (!need("N*m")) return false;
      if (!parse_double(v, 0, 1, &d)) return bad("0..1 N*m");
      o.world.backbone_nm = d;
    } else if (a == "--clock-offset-us") {
      if (!need("microseconds")) return false;
      if (!parse_u64(v, 0, 10000000, &u)) return bad("0..10000000 us");
      o.world.max_clock_offset_us = static_cast<uint32_t>(u);
    } else if (a == "--phy-mbps") {
      if (!need("a rate in Mbit/s")) return false;
      if (!parse_double(v, 0, 1000, &d) || !phy_rate_from_mbps(d, &o.world.air.phy)) {
        return bad("1, 2, 5.5, 11, 6, 9, 12, 18, 24, 36, 48 or 54");
      }
      o.world.air.enabled = true;
    } else if (a == "--clock-ppm") {
      if (!need("parts per million")) return false;
      if (!parse_u64(v, 0, 500, &u)) return bad("0..500 ppm");
      o.world.clock_drift_ppm = static_cast<uint32_t>(u);
      clock_ppm_given = true;
    } else if (a == "--module-broadcast") {
      o.world.radio.module_broadcast = true;
    } else if (a == "--synthetic-phase") {
      if (!need("FRAMES:BYTES")) return false;
      const auto parts = split(v, ':');
      uint64_t frames = 0, bytes = 0;
      if (parts.size() != 2 || !parse_u64(parts[0].c_str(), 0, 16, &frames) ||
          !parse_u64(parts[1].c_str(), 1, RadioChannel::kMaxFrame, &bytes)) {
        return bad("FRAMES:BYTES with FRAMES 0..16 and BYTES 1..250");
      }
      o.world.synthetic_frames = static_cast<uint32_t>(frames);
      o.world.synthetic_bytes = static_cast<uint32_t>(bytes);
    } else if (a == "--fault") {
      if (!need("TICK:NAME:TARGET[:VALUE]")) return false;
      const auto parts = split(v, ':');
      ScheduledFault f;
      uint64_t target = 0, value = 0;
      if (parts.size() < 3 || parts.size() > 4 || !parse_u64(parts[0].c_str(), 0, UINT64_MAX, &f.at_tick) ||
          !fault_from_name(parts[1], &f.fault) || !parse_u64(parts[2].c_str(), 0, 255, &target) ||
          (parts.size() == 4 && !parse_u64(parts[3].c_str(), 0, UINT32_MAX, &value))) {
        return bad("TICK:NAME:TARGET[:VALUE] with NAME a schema fault (cut_link, reboot_module, ...)");
      }
      f.target = static_cast<uint32_t>(target);
      f.value = static_cast<uint32_t>(value);
      o.faults.push_back(f);
    } else if (a == "--stdio" || a == "--pty") {
      if (o.io != IoMode::none) return fail("choose one of --stdio, --pty, --tcp");
      o.io = a == "--stdio" ? IoMode::stdio : IoMode::pty;
    } else if (a == "--tcp") {
      if (o.io != IoMode::none) return fail("choose one of --stdio, --pty, --tcp");
      if (!need("a port")) return false;
      if (!parse_u64(v, 0, 65535, &u)) return bad("0..65535");
      o.io = IoMode::tcp;
      o.tcp_port = static_cast<int>(u);
    } else if (a == "--bind") {
      if (!need("an IPv4 address")) return false;
      o.tcp_bind = v;
      bind_given = true;
    } else {
      return fail("unknown option '" + a + "' (see --help)");
    }
  }
  if (o.help || o.version) {
    *out = o;
    return true;
  }
  if (!have_modules) return fail("--modules N is required");
  if (o.io == IoMode::none) return fail("choose one of --stdio, --pty, --tcp PORT");
  if (bind_given && o.io != IoMode::tcp) return fail("--bind only applies to --tcp");
  if (o.world.air.enabled && o.world.radio.ideal) {
    return fail("--phy-mbps needs the realistic radio (--radio ideal is instant and has no airtime)");
  }
  // The airtime model is the physical channel, and brings physical clocks
  // with it; without it the clocks stay exact so today's runs are unchanged.
  if (o.world.air.enabled && !clock_ppm_given) o.world.clock_drift_ppm = 50;
  o.world.spread.resistance *= spread_scale;
  o.world.spread.ke *= spread_scale;
  o.world.spread.coulomb *= spread_scale;
  o.world.spread.viscous *= spread_scale;
  o.world.spread.inertia *= spread_scale;
  for (const ScheduledFault& f : o.faults) {
    const bool encoder = f.fault >= proto::Fault::encoder_off && f.fault <= proto::Fault::encoder_ok;
    const uint32_t limit = static_cast<uint32_t>(encoder ? 2 * o.world.modules : o.world.modules);
    const bool needs_target = f.fault != proto::Fault::stall_coordinator && f.fault != proto::Fault::corrupt_serial &&
                              f.fault != proto::Fault::reboot_coordinator && f.fault != proto::Fault::kill_coordinator;
    if (needs_target && f.target >= limit) {
      return fail("--fault: target " + std::to_string(f.target) + " outside 0.." + std::to_string(limit - 1));
    }
  }
  *out = o;
  return true;
}

}  // namespace sg::sim
