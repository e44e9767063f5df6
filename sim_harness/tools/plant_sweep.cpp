// sg-plant-sweep: the paper's Fig. 2A protocol on the plant model alone, to
// calibrate it. One subgraph of N legs, all-to-all weights k/N, the law
// cmp_i = clamp(base + k/N sum sin(theta_j - theta_i)) evaluated every tick
// from encoder angles (12-bit), applied after a radio latency. k is swept
// 0..k_max in steps of 5; each value runs 8 s, then k = 0 for 0.4 s (as in
// the paper); r is averaged over the last 4 s of each 8 s window. The first k
// with r > 0.9 is the critical coupling. This is an independent reference of
// the control law (double precision), not the firmware core; the emulator's
// end-to-end tests exercise the real core.
//
//   sg-plant-sweep [--plant realistic|ideal] [--trials T] [--seed S] [--kmax K] [--tick-ms T]
//                  [--latency-ms L] [--base CMP] [--sizes 7,8,9]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "sg/sim/leg_plant.hpp"

namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr int kTop = 2000;

struct Options {
  bool ideal = false;
  int trials = 20;
  uint64_t seed = 1;
  int k_max = 200;
  double tick_s = 0.075;
  double latency_s = 0.003;
  double step_s = 0.001;
  int base = 1000;
  std::vector<int> sizes{7, 8, 9};
};

double order_r(const std::vector<double>& th) {
  double c = 0, s = 0;
  for (double t : th) {
    c += std::cos(t);
    s += std::sin(t);
  }
  return std::hypot(c, s) / static_cast<double>(th.size());
}

// Runs one subgraph through the sweep; returns the critical k or -1.
int sweep(const Options& o, int n, uint32_t trial, std::vector<double>* r_by_k) {
  const sg::sim::LegParams nominal = sg::sim::nominal_leg_params(sg::sim::MotorDesign{});
  std::vector<sg::sim::LegPlant> legs;
  std::vector<double> base(n, o.base);
  sg::sim::Rng init(o.seed, sg::sim::RngStream::initial_angle, trial);
  for (int i = 0; i < n; ++i) {
    if (o.ideal) {
      // Natural frequencies N(2 Hz, 0.2 Hz) assigned through the linear curve, as the paper calibrates.
      legs.push_back(sg::sim::LegPlant::ideal(4.0));
      sg::sim::Rng rng(o.seed, sg::sim::RngStream::plant_spread, trial * 256u + static_cast<uint32_t>(i));
      base[i] = std::clamp((2.0 + 0.2 * rng.normal()) / 4.0 * kTop, 0.0, double(kTop));
    } else {
      sg::sim::Rng rng(o.seed, sg::sim::RngStream::plant_spread, trial * 256u + static_cast<uint32_t>(i));
      legs.emplace_back(sg::sim::spread_leg_params(nominal, sg::sim::LegSpread{}, rng));
    }
    legs.back().set_angle_rad(init.uniform(0, kTwoPi));
  }
  const int steps_per_tick = static_cast<int>(std::lround(o.tick_s / o.step_s));
  const int latency_steps = static_cast<int>(std::lround(o.latency_s / o.step_s));
  std::vector<double> duty(n), pending(n), theta(n);
  for (int i = 0; i < n; ++i) duty[i] = pending[i] = base[i] / kTop;
  int critical = -1;
  auto run = [&](double k, double seconds, double measure_from_s) {
    const int ticks = static_cast<int>(seconds / o.tick_s);
    const int first_measured = static_cast<int>(measure_from_s / o.tick_s);
    double r_sum = 0;
    int r_count = 0;
    for (int t = 0; t < ticks; ++t) {
      for (int i = 0; i < n; ++i) {
        // 12-bit absolute encoder.
        theta[i] = std::floor(legs[i].angle_rad() / kTwoPi * 4096.0) * kTwoPi / 4096.0;
      }
      if (t >= first_measured) {
        r_sum += order_r(theta);
        ++r_count;
      }
      for (int i = 0; i < n; ++i) {
        double s = 0;
        for (int j = 0; j < n; ++j) s += std::sin(theta[j] - theta[i]);
        pending[i] = std::clamp(std::round(base[i] + k / n * s), 0.0, double(kTop)) / kTop;
      }
      for (int st = 0; st < steps_per_tick; ++st) {
        if (st == latency_steps) duty = pending;
        for (int i = 0; i < n; ++i) legs[i].step(o.step_s, duty[i]);
      }
    }
    return r_count ? r_sum / r_count : 0.0;
  };
  run(0, 2.0, 2.0);
  for (int k = 0; k <= o.k_max; k += 5) {
    const double r = run(k, 8.0, 4.0);
    if (r_by_k) r_by_k->push_back(r);
    if (critical < 0 && r > 0.9) critical = k;
    run(0, 0.4, 0.4);
  }
  return critical;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "missing value after %s\n", argv[i]);
        std::exit(2);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--plant")) o.ideal = !std::strcmp(next(), "ideal");
    else if (!std::strcmp(argv[i], "--trials")) o.trials = std::atoi(next());
    else if (!std::strcmp(argv[i], "--seed")) o.seed = std::strtoull(next(), nullptr, 0);
    else if (!std::strcmp(argv[i], "--kmax")) o.k_max = std::atoi(next());
    else if (!std::strcmp(argv[i], "--tick-ms")) o.tick_s = std::atof(next()) / 1000.0;
    else if (!std::strcmp(argv[i], "--latency-ms")) o.latency_s = std::atof(next()) / 1000.0;
    else if (!std::strcmp(argv[i], "--base")) o.base = std::atoi(next());
    else if (!std::strcmp(argv[i], "--sizes")) {
      o.sizes.clear();
      for (const char* p = next(); *p;) {
        o.sizes.push_back(std::atoi(p));
        while (*p && *p != ',') ++p;
        if (*p == ',') ++p;
      }
    } else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  std::printf("{\"plant\":\"%s\",\"tick_ms\":%.1f,\"latency_ms\":%.1f,\"k_max\":%d,\"trials\":%d,\"results\":[",
              o.ideal ? "ideal" : "realistic", o.tick_s * 1000, o.latency_s * 1000, o.k_max, o.trials);
  for (size_t si = 0; si < o.sizes.size(); ++si) {
    const int n = o.sizes[si];
    std::vector<int> ks;
    std::vector<double> r_mean;
    int failed = 0;
    for (int t = 0; t < o.trials; ++t) {
      std::vector<double> r;
      const int kc = sweep(o, n, static_cast<uint32_t>(n * 1000 + t), &r);
      if (kc < 0) ++failed; else ks.push_back(kc);
      if (r_mean.empty()) r_mean.assign(r.size(), 0.0);
      for (size_t i = 0; i < r.size(); ++i) r_mean[i] += r[i] / o.trials;
    }
    std::sort(ks.begin(), ks.end());
    double mean = 0;
    for (int k : ks) mean += k;
    mean = ks.empty() ? 0 : mean / ks.size();
    std::printf("%s{\"N\":%d,\"synced\":%zu,\"not_synced\":%d,\"k_c_mean\":%.1f,\"k_c_min\":%d,\"k_c_median\":%d,"
                "\"k_c_max\":%d,\"mean_r_by_k\":[",
                si ? "," : "", n, ks.size(), failed, mean, ks.empty() ? -1 : ks.front(),
                ks.empty() ? -1 : ks[ks.size() / 2], ks.empty() ? -1 : ks.back());
    for (size_t i = 0; i < r_mean.size(); ++i) std::printf("%s%.3f", i ? "," : "", r_mean[i]);
    std::printf("]}");
  }
  std::printf("]}\n");
  return 0;
}
