#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "sg/fast_math.hpp"
#include "sg/graph_table.hpp"
#include "sg/law.hpp"
#include "sg/order.hpp"
#include "table_builder.hpp"

using sgtest::make_table;
using sgtest::TestEdge;

namespace {

std::unique_ptr<sg::GraphTable> compile(const std::vector<uint8_t>& blob) {
  auto seen = std::make_unique<sg::EdgeSeen>();
  sg::TableInfo info;
  sg::TableError err;
  REQUIRE(sg::validate_table(blob.data(), blob.size(), seen.get(), &info, &err) == sg::Status::ok);
  auto t = std::make_unique<sg::GraphTable>();
  t->compile(blob.data(), blob.size(), info);
  return t;
}

sg::PhaseVectors phases_from_counts(const std::vector<uint16_t>& counts) {
  sg::PhaseVectors p{};
  for (size_t i = 0; i < counts.size(); ++i) {
    const sg::SinCos sc = sg::sincos_counts(counts[i]);
    p.sin_v[i] = sc.s;
    p.cos_v[i] = sc.c;
  }
  return p;
}

}  // namespace

TEST_CASE("law: hand-computed case at quarter-turn angles") {
  // theta = 0, pi/2, pi, 3pi/2 (exact in counts)
  //   cmp0 = 1000 + (-50) sin(pi - 0) + 200 sin(3pi/2 - 0) = 800
  //   cmp1 = 1200 + 100 sin(0 - pi/2)                      = 1100
  //   cmp2 =  800 (no edges in), cmp3 = 1500 + 30 sin(pi/2 - 3pi/2) = 1500
  auto t = compile(make_table(2, 0, {1000, 1200, 800, 1500}, {{2, 0, -50.0f}, {0, 1, 100.0f}, {3, 0, 200.0f}, {1, 3, 30.0f}}));
  const auto p = phases_from_counts({0, 16384, 32768, 49152});
  uint16_t cmp[4] = {};
  sg::compute_law(*t, p, nullptr, 0, nullptr, cmp);
  CHECK(cmp[0] == 800);
  CHECK(cmp[1] == 1100);
  CHECK(cmp[2] == 800);
  CHECK(cmp[3] == 1500);
}

TEST_CASE("law agrees with a double-precision evaluation on a random graph") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> wdist(-300.0f, 300.0f);
  std::uniform_int_distribution<int> adist(0, 65535);
  const int modules = 9;
  std::vector<uint16_t> bases;
  for (int i = 0; i < 2 * modules; ++i) bases.push_back(static_cast<uint16_t>(600 + 40 * i));
  std::vector<TestEdge> edges;
  for (int i = 0; i < 2 * modules; ++i)
    for (int j = 0; j < 2 * modules; ++j)
      if (i != j && (i + j) % 3 != 0) edges.push_back({static_cast<uint8_t>(j), static_cast<uint8_t>(i), wdist(rng)});
  auto t = compile(make_table(modules, 0, bases, edges));
  std::vector<uint16_t> counts;
  for (int i = 0; i < 2 * modules; ++i) counts.push_back(static_cast<uint16_t>(adist(rng)));
  const auto p = phases_from_counts(counts);
  uint16_t cmp[18] = {};
  sg::compute_law(*t, p, nullptr, 0, nullptr, cmp);
  for (int i = 0; i < 2 * modules; ++i) {
    double v = bases[i];
    for (const TestEdge& e : edges)
      if (e.dst == i) v += e.weight * std::sin((counts[e.src] - static_cast<double>(counts[i])) * 2.0 * M_PI / 65536.0);
    const double expect = std::fmin(2000.0, std::fmax(0.0, v));
    CAPTURE(i);
    CHECK(std::fabs(cmp[i] - expect) <= 0.5 + 1e-3);
  }
}

TEST_CASE("law clamps to 0..TOP") {
  auto t = compile(make_table(1, 0, {1990, 10}, {{1, 0, 100.0f}, {0, 1, 100.0f}}));
  const auto p = phases_from_counts({0, 16384});  // sin(th1 - th0) = 1, sin(th0 - th1) = -1
  uint16_t cmp[2] = {};
  sg::compute_law(*t, p, nullptr, 0, nullptr, cmp);
  CHECK(cmp[0] == 2000);
  CHECK(cmp[1] == 0);
  CHECK(sg::to_comparator(2000.4f, 5) == 2000);
  CHECK(sg::to_comparator(-0.4f, 5) == 0);
  CHECK(sg::to_comparator(1234.5f, 5) == 1235);
  CHECK(sg::to_comparator(1e30f, 5) == 2000);
}

TEST_CASE("NaN or infinity never reaches an output: the base is used") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  CHECK(sg::to_comparator(nan, 700) == 700);
  CHECK(sg::to_comparator(inf, 700) == 700);
  CHECK(sg::to_comparator(-inf, 700) == 700);
  auto t = compile(make_table(1, 0, {900, 400}, {{1, 0, 100.0f}, {0, 1, 100.0f}}));
  sg::PhaseVectors p = phases_from_counts({0, 1000});
  p.sin_v[1] = nan;  // a corrupted phase vector
  uint16_t cmp[2] = {};
  sg::compute_law(*t, p, nullptr, 0, nullptr, cmp);
  CHECK(cmp[0] == 900);
  CHECK(cmp[1] == 400);
}

TEST_CASE("held nodes keep their base; their angles still drive others; unknown angles pull nobody") {
  auto t = compile(make_table(2, 0, {1000, 1000, 1000, 1000}, {{2, 0, 100.0f}, {0, 2, 100.0f}, {3, 1, 100.0f}}));
  sg::PhaseVectors p = phases_from_counts({0, 0, 16384, 0});
  p.sin_v[3] = 0.0f;  // node 3 never reported
  p.cos_v[3] = 0.0f;
  const uint8_t hold[4] = {0, 0, 1, 1};  // module 1 deactivated
  uint16_t cmp[4] = {};
  sg::compute_law(*t, p, nullptr, 0, hold, cmp);
  CHECK(cmp[0] == 1100);  // pulled by the held node's last angle
  CHECK(cmp[1] == 1000);  // node 3 unknown: no pull
  CHECK(cmp[2] == 1000);
  CHECK(cmp[3] == 1000);
}

TEST_CASE("extra (learned) edges add to the table's edges") {
  auto t = compile(make_table(1, 0, {1000, 1000}, {}));
  const auto p = phases_from_counts({16384, 0});
  const sg::ExtraEdge extra[3] = {{0, 1, 50.0f}, {1, 0, 50.0f}, {0, 9, 1.0f}};
  uint16_t cmp[2] = {};
  sg::compute_law(*t, p, extra, 3, nullptr, cmp);
  CHECK(cmp[1] == 1050);
  CHECK(cmp[0] == 950);
}

TEST_CASE("order parameter and wrapped phase error") {
  sg::PhaseVectors p = phases_from_counts({0, 32768, 0, 32768, 0, 32768});
  auto o = sg::compute_order(p, nullptr, 6);
  CHECK(o.r_left == doctest::Approx(1.0));
  CHECK(o.r_right == doctest::Approx(1.0));
  CHECK(o.n_left == 3);
  CHECK(o.psi_left_rad == doctest::Approx(0.0).epsilon(1e-6));
  CHECK(std::fabs(o.psi_right_rad) == doctest::Approx(M_PI));
  CHECK(std::fabs(sg::phase_error_rad(o, static_cast<float>(M_PI))) < 1e-5);
  CHECK(std::fabs(sg::phase_error_rad(o, -static_cast<float>(M_PI))) < 1e-5);
  CHECK(std::fabs(sg::phase_error_rad(o, 0.0f)) == doctest::Approx(M_PI));
  // left nodes spread evenly: r = 0
  p = phases_from_counts({0, 0, 21845, 0, 43690, 0});
  o = sg::compute_order(p, nullptr, 6);
  CHECK(o.r_left < 1e-4);
  // excluded nodes do not count
  const uint8_t include[6] = {1, 1, 0, 1, 0, 1};
  o = sg::compute_order(p, include, 6);
  CHECK(o.n_left == 1);
  CHECK(o.r_left == doctest::Approx(1.0));
  // a known wrap case: left at +170 deg, right at -170 deg -> difference -20 deg, not 340
  p = phases_from_counts({sg::rad_to_counts(2.967f), sg::rad_to_counts(-2.967f)});
  o = sg::compute_order(p, nullptr, 2);
  CHECK(sg::phase_error_rad(o, 0.0f) == doctest::Approx(-0.349).epsilon(0.01));
}
