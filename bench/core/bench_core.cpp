// Benchmarks the per-tick compute of the firmware core (node sin/cos, the
// law over every edge, order parameters) on the paper's topologies and a
// sweep of edge counts, against a plain single-precision edge-list loop.
// Prints one JSON object. Run: build/bench/core/sg_core_bench
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "sg/fast_math.hpp"
#include "sg/graph_table.hpp"
#include "sg/law.hpp"
#include "sg/order.hpp"

namespace {

struct Edge {
  uint8_t src;
  uint8_t dst;
  float w;
};

std::vector<uint8_t> blob_of(int modules, const std::vector<Edge>& edges) {
  std::vector<uint8_t> b = {1, static_cast<uint8_t>(modules), 0, 0, 0, 0, 0, 0,
                            static_cast<uint8_t>(edges.size()), static_cast<uint8_t>(edges.size() >> 8)};
  for (int i = 0; i < 2 * modules; ++i) {
    b.push_back(static_cast<uint8_t>(1000 & 0xFF));
    b.push_back(static_cast<uint8_t>(1000 >> 8));
  }
  for (const Edge& e : edges) {
    b.push_back(e.src);
    b.push_back(e.dst);
    uint8_t w[4];
    std::memcpy(w, &e.w, 4);
    b.insert(b.end(), w, w + 4);
  }
  return b;
}

// Complete graph inside each side (left = even nodes, right = odd nodes).
std::vector<Edge> complete_sides(int modules, float k) {
  std::vector<Edge> e;
  const float w = k / static_cast<float>(modules);
  for (int side = 0; side < 2; ++side)
    for (int i = 0; i < modules; ++i)
      for (int j = 0; j < modules; ++j)
        if (i != j) e.push_back({static_cast<uint8_t>(2 * j + side), static_cast<uint8_t>(2 * i + side), w});
  return e;
}

// Random d-regular graph per side (configuration model with retries), both directions.
std::vector<Edge> regular_sides(int modules, int d, float k, std::mt19937& rng) {
  std::vector<Edge> out;
  for (int side = 0; side < 2; ++side) {
    for (;;) {
      std::vector<int> stubs;
      for (int i = 0; i < modules; ++i)
        for (int s = 0; s < d; ++s) stubs.push_back(i);
      std::shuffle(stubs.begin(), stubs.end(), rng);
      std::set<std::pair<int, int>> pairs;
      bool ok = true;
      for (size_t s = 0; s + 1 < stubs.size(); s += 2) {
        int a = stubs[s], b = stubs[s + 1];
        if (a == b || pairs.count({std::min(a, b), std::max(a, b)})) {
          ok = false;
          break;
        }
        pairs.insert({std::min(a, b), std::max(a, b)});
      }
      if (!ok) continue;
      for (auto [a, b] : pairs) {
        out.push_back({static_cast<uint8_t>(2 * a + side), static_cast<uint8_t>(2 * b + side), k / d});
        out.push_back({static_cast<uint8_t>(2 * b + side), static_cast<uint8_t>(2 * a + side), k / d});
      }
      break;
    }
  }
  return out;
}

void add_inter_links(std::vector<Edge>& e, int modules, int links, std::mt19937& rng) {
  std::uniform_int_distribution<int> m(0, modules - 1);
  std::set<std::pair<int, int>> used;
  while (static_cast<int>(used.size()) < links) {
    const int l = 2 * m(rng), r = 2 * m(rng) + 1;
    if (!used.insert({l, r}).second) continue;
    const float g = (used.size() % 2) ? 30.0f : -30.0f;
    e.push_back({static_cast<uint8_t>(l), static_cast<uint8_t>(r), g});
    e.push_back({static_cast<uint8_t>(r), static_cast<uint8_t>(l), g});
  }
}

template <class F>
double best_ns_per_call(F&& f) {
  using clock = std::chrono::steady_clock;
  double best = 1e300;
  for (int batch = 0; batch < 15; ++batch) {
    size_t calls = 0;
    const auto t0 = clock::now();
    auto t1 = t0;
    do {
      for (int i = 0; i < 64; ++i) f();
      calls += 64;
      t1 = clock::now();
    } while (std::chrono::duration<double>(t1 - t0).count() < 0.02);
    best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(calls));
  }
  return best;
}

volatile uint32_t g_sink = 0;

struct Result {
  const char* name;
  int modules;
  size_t edges;
  double ns_per_tick;
  double ns_law;
  double ns_reference;
};

Result measure(const char* name, int modules, const std::vector<Edge>& edges) {
  const std::vector<uint8_t> blob = blob_of(modules, edges);
  auto seen = std::make_unique<sg::EdgeSeen>();
  auto table = std::make_unique<sg::GraphTable>();
  sg::TableInfo info;
  sg::TableError err;
  if (sg::validate_table(blob.data(), blob.size(), seen.get(), &info, &err) != sg::Status::ok) {
    std::fprintf(stderr, "bench table rejected: %s (%u)\n", err.reason, err.detail);
    std::exit(1);
  }
  table->compile(blob.data(), blob.size(), info);
  const int nodes = 2 * modules;
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> ang(0, 65535);
  std::vector<uint16_t> counts(nodes);
  for (auto& c : counts) c = static_cast<uint16_t>(ang(rng));
  sg::PhaseVectors phase{};
  uint16_t cmp[sg::kMaxNodes] = {};
  uint8_t include[sg::kMaxNodes];
  std::fill(include, include + sg::kMaxNodes, 1);

  // The whole per-tick compute: node sin/cos, law, order parameters.
  const double ns_tick = best_ns_per_call([&] {
    for (int i = 0; i < nodes; ++i) {
      const sg::SinCos sc = sg::sincos_counts(counts[i]);
      phase.sin_v[i] = sc.s;
      phase.cos_v[i] = sc.c;
    }
    sg::compute_law(*table, phase, nullptr, 0, nullptr, cmp);
    const sg::OrderParams o = sg::compute_order(phase, include, nodes);
    g_sink = g_sink + cmp[0] + static_cast<uint32_t>(o.r_left * 100.0f);
    counts[0] = static_cast<uint16_t>(counts[0] + 1);
  });
  const double ns_law = best_ns_per_call([&] {
    sg::compute_law(*table, phase, nullptr, 0, nullptr, cmp);
    g_sink = g_sink + cmp[1];
  });
  // Reference: a plain single-precision edge list in blob order, same maths.
  std::vector<float> acc(nodes);
  const double ns_ref = best_ns_per_call([&] {
    std::fill(acc.begin(), acc.end(), 0.0f);
    for (const Edge& e : edges) {
      acc[e.dst] += e.w * (phase.sin_v[e.src] * phase.cos_v[e.dst] - phase.cos_v[e.src] * phase.sin_v[e.dst]);
    }
    g_sink = g_sink + static_cast<uint32_t>(acc[0]);
  });
  return {name, modules, edges.size(), ns_tick, ns_law, ns_ref};
}

void print_result(const Result& r, bool last) {
  const double e = static_cast<double>(r.edges);
  std::printf(
      "    {\"name\": \"%s\", \"modules\": %d, \"edges\": %zu, \"ns_per_tick\": %.1f, \"ns_law\": %.1f, "
      "\"edge_updates_per_s\": %.4g, \"reference_ns\": %.1f, \"reference_edge_updates_per_s\": %.4g, "
      "\"law_vs_reference\": %.3f}%s\n",
      r.name, r.modules, r.edges, r.ns_per_tick, r.ns_law, e / (r.ns_law * 1e-9), r.ns_reference,
      e / (r.ns_reference * 1e-9), r.ns_law / r.ns_reference, last ? "" : ",");
}

}  // namespace

int main() {
  std::mt19937 rng(42);
  std::vector<Edge> paper9 = complete_sides(9, 80.0f);
  add_inter_links(paper9, 9, 6, rng);
  std::vector<Edge> reg64 = regular_sides(64, 6, 80.0f, rng);
  const Result cases[2] = {measure("9_modules_complete_6_links", 9, paper9),
                           measure("64_modules_random_6_regular", 64, reg64)};

  // Sweep: 64 modules, growing prefixes of the complete graph plus cross edges up to 8192.
  std::vector<Edge> all = complete_sides(64, 80.0f);
  for (int i = 0; i < 128 && all.size() < 8192; i += 2)
    for (int j = 1; j < 128 && all.size() < 8192; j += 2) all.push_back({static_cast<uint8_t>(j), static_cast<uint8_t>(i), 1.0f});
  std::shuffle(all.begin(), all.end(), rng);
  std::vector<Result> sweep;
  for (size_t n : {256u, 512u, 1024u, 2048u, 4096u, 8192u}) {
    std::vector<Edge> sub(all.begin(), all.begin() + static_cast<long>(n));
    sweep.push_back(measure("sweep", 64, sub));
  }
  // Least-squares line ns_law = a + b * edges, and how well it fits.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const Result& r : sweep) {
    sx += r.edges;
    sy += r.ns_law;
    sxx += static_cast<double>(r.edges) * r.edges;
    sxy += r.edges * r.ns_law;
  }
  const double n = static_cast<double>(sweep.size());
  const double b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double a = (sy - b * sx) / n;
  double ss_res = 0, ss_tot = 0;
  for (const Result& r : sweep) {
    ss_res += std::pow(r.ns_law - (a + b * r.edges), 2);
    ss_tot += std::pow(r.ns_law - sy / n, 2);
  }

  std::printf("{\n  \"benchmark\": \"sg_core law per tick\",\n  \"cases\": [\n");
  print_result(cases[0], false);
  print_result(cases[1], true);
  std::printf("  ],\n  \"sweep\": [\n");
  for (size_t i = 0; i < sweep.size(); ++i) print_result(sweep[i], i + 1 == sweep.size());
  std::printf("  ],\n  \"sweep_fit\": {\"ns_fixed\": %.1f, \"ns_per_edge\": %.4f, \"r2\": %.5f},\n", a, b,
              1.0 - ss_res / ss_tot);
  std::printf("  \"target_edge_updates_per_s\": 2e8,\n  \"sink\": %u\n}\n", static_cast<unsigned>(g_sink));
  return 0;
}
