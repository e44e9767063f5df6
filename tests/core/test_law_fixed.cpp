// The integer law against the float law: same tables, same angles, results
// within one comparator count at the paper's weights; no overflow at the
// protocol's extreme weights; the Q14 sine against the float sine.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

#include "sg/fast_math.hpp"
#include "sg/graph_table.hpp"
#include "sg/law.hpp"
#include "sg/law_fixed.hpp"
#include "table_builder.hpp"

namespace {

struct Compiled {
  std::unique_ptr<sg::GraphTable> table = std::make_unique<sg::GraphTable>();
  std::unique_ptr<sg::FixedLaw> fixed = std::make_unique<sg::FixedLaw>();
};

Compiled compile(uint8_t modules, const std::vector<uint16_t>& bases, const std::vector<sgtest::TestEdge>& edges,
                 float extra_bound = 0.0f) {
  const auto blob = sgtest::make_table(modules, 0, bases, edges);
  auto seen = std::make_unique<sg::EdgeSeen>();
  sg::TableInfo info{};
  sg::TableError err{};
  REQUIRE(sg::validate_table(blob.data(), blob.size(), seen.get(), &info, &err) == sg::Status::ok);
  Compiled c;
  c.table->compile(blob.data(), blob.size(), info);
  c.fixed->prepare(*c.table, extra_bound);
  return c;
}

struct Phases {
  sg::PhaseVectors f{};
  sg::FixedPhase q{};
};

Phases phases(const std::vector<uint16_t>& counts, const std::vector<bool>& known) {
  Phases p;
  for (size_t i = 0; i < counts.size(); ++i) {
    if (!known[i]) continue;
    const sg::SinCos sc = sg::sincos_counts(counts[i]);
    p.f.sin_v[i] = sc.s;
    p.f.cos_v[i] = sc.c;
    const sg::SinCosQ14 q = sg::sincos_q14(counts[i]);
    p.q.v[i] = q;
  }
  return p;
}

// Largest |fixed - float| over `draws` random angle sets.
int worst_difference(const Compiled& c, size_t nodes, int draws, uint32_t seed, int* differing = nullptr) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> angle(0, 65535);
  int worst = 0;
  int n_diff = 0;
  for (int d = 0; d < draws; ++d) {
    std::vector<uint16_t> counts(nodes);
    for (auto& a : counts) a = static_cast<uint16_t>(angle(rng));
    const Phases p = phases(counts, std::vector<bool>(nodes, true));
    uint16_t out_f[sg::kMaxNodes] = {};
    uint16_t out_q[sg::kMaxNodes] = {};
    sg::compute_law(*c.table, p.f, nullptr, 0, nullptr, out_f);
    c.fixed->compute(*c.table, p.q, nullptr, 0, nullptr, out_q);
    for (size_t i = 0; i < nodes; ++i) {
      const int diff = std::abs(int{out_f[i]} - int{out_q[i]});
      worst = std::max(worst, diff);
      n_diff += diff != 0;
    }
  }
  if (differing != nullptr) *differing = n_diff;
  return worst;
}

// The paper's network (eqs. 2-3): two complete subgraphs of the left and the
// right legs with weight k/N, and `inter` left-right links of weight +-g/N.
std::vector<sgtest::TestEdge> paper_edges(int modules, float k, float g, int inter, int positive) {
  std::vector<sgtest::TestEdge> e;
  const float n = static_cast<float>(modules);
  for (int side = 0; side < 2; ++side)
    for (int a = 0; a < modules; ++a)
      for (int b = 0; b < modules; ++b)
        if (a != b) e.push_back({static_cast<uint8_t>(2 * a + side), static_cast<uint8_t>(2 * b + side), k / n});
  for (int m = 0; m < inter; ++m) {
    const float w = (m < positive ? g : -g) / n;
    e.push_back({static_cast<uint8_t>(2 * m), static_cast<uint8_t>(2 * m + 1), w});
    e.push_back({static_cast<uint8_t>(2 * m + 1), static_cast<uint8_t>(2 * m), w});
  }
  return e;
}

}  // namespace

TEST_CASE("Q14 sine and cosine stay within one Q14 step of the float ones at every angle") {
  int worst = 0;
  for (uint32_t counts = 0; counts < 65536; ++counts) {
    const sg::SinCos f = sg::sincos_counts(static_cast<uint16_t>(counts));
    const sg::SinCosQ14 q = sg::sincos_q14(static_cast<uint16_t>(counts));
    worst = std::max(worst, std::abs(int{q.s} - static_cast<int>(std::lround(f.s * 16384.0f))));
    worst = std::max(worst, std::abs(int{q.c} - static_cast<int>(std::lround(f.c * 16384.0f))));
  }
  CHECK(worst <= 1);
  CHECK(sg::sincos_q14(0).c == sg::kQ14One);
  CHECK(sg::sincos_q14(16384).s == sg::kQ14One);
  CHECK(sg::sincos_q14(32768).c == -sg::kQ14One);
}

TEST_CASE("the paper's network: the integer law is within one count of the float law") {
  for (float k : {100.0f, 300.0f, 600.0f}) {
    for (int positive : {0, 3, 6}) {
      std::vector<uint16_t> bases(18);
      for (size_t i = 0; i < bases.size(); ++i) bases[i] = static_cast<uint16_t>(850 + 17 * i);
      const Compiled c = compile(9, bases, paper_edges(9, k, 450.0f, 6, positive));
      CAPTURE(k);
      CAPTURE(positive);
      CHECK(c.fixed->fraction_bits() >= 5);
      int differing = 0;
      CHECK(worst_difference(c, 18, 2000, static_cast<uint32_t>(k) + positive, &differing) <= 1);
      CHECK(differing < 2000 * 18 / 20);  // off by one only near a rounding boundary
    }
  }
}

TEST_CASE("64 modules 6-regular and the full 8192-edge table stay within one count") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> weight(-60.0f, 60.0f);
  std::vector<sgtest::TestEdge> regular;
  for (int dst = 0; dst < 128; ++dst)
    for (int k = 1; k <= 6; ++k) regular.push_back({static_cast<uint8_t>((dst + 2 * k) % 128), static_cast<uint8_t>(dst),
                                                    weight(rng)});
  const Compiled r = compile(64, std::vector<uint16_t>(128, 1000), regular);
  CHECK(worst_difference(r, 128, 300, 11) <= 1);

  std::vector<sgtest::TestEdge> full;
  std::uniform_real_distribution<float> small(-8.0f, 8.0f);
  for (int dst = 0; dst < 128 && full.size() < sg::kMaxEdges; ++dst)
    for (int src = 0; src < 128 && full.size() < sg::kMaxEdges; ++src)
      if (src != dst) full.push_back({static_cast<uint8_t>(src), static_cast<uint8_t>(dst), small(rng)});
  REQUIRE(full.size() == sg::kMaxEdges);
  const Compiled m = compile(64, std::vector<uint16_t>(128, 1000), full);
  CHECK(worst_difference(m, 128, 50, 12) <= 1);
}

TEST_CASE("extreme weights pick a coarse scale and never overflow") {
  // 127 in-edges of the largest allowed weight into every node: the worst
  // case the protocol admits. (UBSan in the sanitizer build checks that no
  // signed sum overflows.)
  std::vector<sgtest::TestEdge> e;
  for (int dst = 0; dst < 128; ++dst)
    for (int src = 0; src < 128; ++src)
      if (src != dst && e.size() < sg::kMaxEdges)
        e.push_back({static_cast<uint8_t>(src), static_cast<uint8_t>(dst),
                     (src + dst) % 2 ? 100000.0f : -100000.0f});
  const Compiled c = compile(64, std::vector<uint16_t>(128, 1000), e, 1.0e6f);
  CHECK(c.fixed->fraction_bits() < 0);
  CHECK(c.fixed->fraction_bits() >= sg::FixedLaw::kMinFractionBits);
  // Such couplings saturate almost everywhere; where they do not, the error
  // is bounded by the quantization step times the edge count.
  const int bound = static_cast<int>(64 * (1 << -c.fixed->fraction_bits()));
  CHECK(worst_difference(c, 128, 20, 13) <= bound + 1);
}

TEST_CASE("held nodes get their base, unknown angles pull nobody, results clamp to 0..TOP") {
  const Compiled c = compile(2, {1000, 1990, 5, 1000}, {{0, 1, 500.0f}, {1, 0, 500.0f}, {2, 3, -3000.0f}});
  std::vector<uint16_t> counts = {0, 16384, 0, 0};
  const Phases p = phases(counts, {true, true, true, false});
  uint8_t hold[4] = {0, 0, 1, 0};
  uint16_t out_f[sg::kMaxNodes] = {};
  uint16_t out_q[sg::kMaxNodes] = {};
  sg::compute_law(*c.table, p.f, nullptr, 0, hold, out_f);
  c.fixed->compute(*c.table, p.q, nullptr, 0, hold, out_q);
  CHECK(out_q[2] == 5);     // held: its base
  CHECK(out_q[3] == 1000);  // its source (node 2) is known but node 3's own angle is unknown: sin = cos = 0
  CHECK(out_q[1] == 1490);  // 1990 + 500 * sin(0 - pi/2)
  CHECK(out_q[0] == 1500);  // 1000 + 500 * sin(pi/2)
  for (int i = 0; i < 4; ++i) CHECK(out_q[i] == out_f[i]);
  const Compiled sat = compile(1, {1900, 100}, {{0, 1, 5000.0f}, {1, 0, 5000.0f}});
  const Phases s = phases({0, 16384}, {true, true});
  sat.fixed->compute(*sat.table, s.q, nullptr, 0, nullptr, out_q);
  CHECK(out_q[0] == sg::kTop);
  CHECK(out_q[1] == 0);
}

TEST_CASE("learned links are quantized with the table's scale and clamped to the reserved bound") {
  const Compiled c = compile(1, {1000, 1000}, {}, 100.0f);
  const sg::ExtraEdge extra[2] = {{0, 1, 80.0f}, {1, 0, -1.0e5f}};
  sg::FixedExtraEdge q[2];
  REQUIRE(c.fixed->quantize_extras(extra, 2, q, 2) == 2);
  CHECK(q[0].weight_q == 80 * (1 << c.fixed->fraction_bits()));
  CHECK(q[1].weight_q == -100 * (1 << c.fixed->fraction_bits()));  // clamped to the bound
  const Phases p = phases({0, 16384}, {true, true});
  uint16_t out_f[sg::kMaxNodes] = {};
  uint16_t out_q[sg::kMaxNodes] = {};
  const sg::ExtraEdge in_bound[2] = {{0, 1, 80.0f}, {1, 0, -60.0f}};
  REQUIRE(c.fixed->quantize_extras(in_bound, 2, q, 2) == 2);
  sg::compute_law(*c.table, p.f, in_bound, 2, nullptr, out_f);
  c.fixed->compute(*c.table, p.q, q, 2, nullptr, out_q);
  CHECK(out_q[0] == out_f[0]);
  CHECK(out_q[1] == out_f[1]);
}

TEST_CASE("integer order parameters agree with the float ones") {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> angle(0, 65535);
  for (int d = 0; d < 200; ++d) {
    std::vector<uint16_t> counts(18);
    for (auto& a : counts) a = static_cast<uint16_t>(angle(rng) / (1 + d % 8));
    const Phases p = phases(counts, std::vector<bool>(18, true));
    const sg::OrderParams f = sg::compute_order(p.f, nullptr, 18);
    const sg::OrderParams q = sg::compute_order_fixed(p.q, nullptr, 18);
    CHECK(std::fabs(f.r_left - q.r_left) < 1e-3f);
    CHECK(std::fabs(f.r_right - q.r_right) < 1e-3f);
    if (f.r_left > 0.05f) CHECK(std::fabs(sg::wrap_pi(f.psi_left_rad - q.psi_left_rad)) < 5e-3f);
    CHECK(q.n_left == 9);
  }
}

TEST_CASE("the integer order parameter (CORDIC) against a double-precision reference") {
  // Every corner the arithmetic has: empty, aligned (r = 1), the negative x
  // axis (the half-plane flip), angles just either side of it, the largest
  // sums one side can hold, and random sums.
  struct Case {
    int32_t s, c;
    uint16_t n;
  };
  std::vector<Case> cases = {{0, 0, 1},           {0, 16384, 1},       {16384, 0, 1},      {0, -16384, 1},
                             {-16384, 0, 1},      {1, -16384, 1},      {-1, -16384, 1},    {0, 64 * 16384, 64},
                             {0, -64 * 16384, 64}, {-64 * 16384, 0, 64}, {5, 3, 9},          {-7, -2, 3}};
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> count(1, 64);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    const int n = count(rng);
    // a sum of n unit vectors has length <= n: draw inside that disc
    const double a = std::atan2(unit(rng), unit(rng));
    const double len = std::fabs(unit(rng)) * n * 16384.0;
    cases.push_back({static_cast<int32_t>(len * std::sin(a)), static_cast<int32_t>(len * std::cos(a)),
                     static_cast<uint16_t>(n)});
  }
  for (const Case& k : cases) {
    const sg::OrderCounts q = sg::order_counts_q14(k.s, k.c, k.n);
    const double len = std::hypot(static_cast<double>(k.s), static_cast<double>(k.c));
    const double r = std::min(1.0, len / (16384.0 * k.n));
    CHECK(std::fabs(q.r_counts - r * 65535.0) <= 1.0);
    if (len >= 16.0) {  // a direction worth a count: within one count of atan2
      double turns = std::atan2(static_cast<double>(k.s), static_cast<double>(k.c)) / (2.0 * 3.141592653589793);
      if (turns < 0) turns += 1.0;
      const double want = turns * 65536.0;
      double d = std::fabs(q.psi_counts - want);
      d = std::min(d, 65536.0 - d);
      CHECK(d <= 1.0);
    }
  }
  CHECK(sg::order_counts_q14(123, 456, 0).r_counts == 0);
  CHECK(sg::order_counts_q14(0, -16384, 1).psi_counts == 32768);
  // and the float view keeps psi in (-pi, pi]: the negative x axis is +pi
  sg::FixedPhase p{};
  p.v[0] = sg::sincos_q14(32768);
  const uint8_t only_left[2] = {1, 0};
  const sg::OrderParams o = sg::compute_order_fixed(p, only_left, 2);
  CHECK(o.psi_left_rad > 3.14f);
  CHECK(o.r_left_counts == 65535);
}
