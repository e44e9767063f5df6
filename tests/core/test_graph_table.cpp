#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "sg/crc32c.hpp"
#include "sg/graph_table.hpp"
#include "table_builder.hpp"

using sgtest::make_table;
using sgtest::TestEdge;

namespace {

struct Checked {
  sg::Status status;
  sg::TableError err;
  sg::TableInfo info;
};

Checked check(const std::vector<uint8_t>& blob) {
  static_assert(sizeof(sg::EdgeSeen) == 2048, "one bit per (src, dst)");
  auto seen = std::make_unique<sg::EdgeSeen>();
  Checked c{};
  c.status = sg::validate_table(blob.data(), blob.size(), seen.get(), &c.info, &c.err);
  return c;
}

std::vector<uint16_t> bases(size_t n, uint16_t v = 1000) { return std::vector<uint16_t>(n, v); }

}  // namespace

TEST_CASE("a valid table is accepted with its header facts and CRC-32C hash") {
  const auto blob = make_table(2, 50000, {100, 200, 300, 400}, {{0, 1, 1.5f}, {3, 0, -2.0f}});
  const Checked c = check(blob);
  REQUIRE(c.status == sg::Status::ok);
  CHECK(c.info.modules == 2);
  CHECK(c.info.tick_period_us == 50000);
  CHECK(c.info.edge_count == 2);
  CHECK(c.info.hash == sg::crc32c(blob.data(), blob.size()));
}

TEST_CASE("every validation rule has its own status and names the offending item") {
  struct Case {
    const char* name;
    std::vector<uint8_t> blob;
    sg::Status status;
    uint16_t detail;
  };
  auto good = make_table(2, 0, bases(4), {{0, 1, 1.0f}, {1, 0, 1.0f}});
  auto bad_format = good;
  bad_format[0] = 2;
  auto reserved = good;
  reserved[2] = 1;
  auto short_blob = good;
  short_blob.resize(good.size() - 1);
  auto long_blob = good;
  long_blob.resize(good.size() + 1, 0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<Case> cases = {
      {"empty", {}, sg::Status::table_bad_format, sg::kNoDetail},
      {"format byte", bad_format, sg::Status::table_bad_format, 0},
      {"reserved", reserved, sg::Status::table_bad_format, 2},
      {"short", short_blob, sg::Status::table_bad_format, sg::kNoDetail},
      {"trailing", long_blob, sg::Status::table_bad_format, sg::kNoDetail},
      {"65 modules", make_table(65, 0, bases(130), {}), sg::Status::table_capacity, 1},
      {"tick too short", make_table(1, 4999, bases(2), {}), sg::Status::bad_tick_period, 4},
      {"tick too long", make_table(1, 100001, bases(2), {}), sg::Status::bad_tick_period, 4},
      {"base above TOP", make_table(2, 0, {0, 2000, 2001, 5}, {}), sg::Status::table_bad_comparator, 2},
      {"src outside", make_table(2, 0, bases(4), {{0, 1, 1.0f}, {4, 1, 1.0f}}), sg::Status::table_bad_node, 1},
      {"dst outside", make_table(2, 0, bases(4), {{0, 9, 1.0f}}), sg::Status::table_bad_node, 0},
      {"self loop", make_table(2, 0, bases(4), {{0, 1, 1.0f}, {1, 2, 1.0f}, {3, 3, 1.0f}}), sg::Status::table_self_loop, 2},
      {"NaN weight", make_table(2, 0, bases(4), {{0, 1, nan}}), sg::Status::table_bad_weight, 0},
      {"inf weight", make_table(2, 0, bases(4), {{0, 1, 1.0f}, {1, 0, -inf}}), sg::Status::table_bad_weight, 1},
      {"weight too big", make_table(2, 0, bases(4), {{0, 1, 100000.5f}}), sg::Status::table_bad_weight, 0},
      {"duplicate", make_table(2, 0, bases(4), {{0, 1, 1.0f}, {2, 1, 1.0f}, {0, 1, 3.0f}}),
       sg::Status::table_duplicate_edge, 2},
  };
  for (const Case& k : cases) {
    CAPTURE(k.name);
    const Checked c = check(k.blob);
    CHECK(c.status == k.status);
    CHECK(c.err.status == k.status);
    CHECK(c.err.detail == k.detail);
    CHECK(std::strlen(c.err.reason) > 0);
  }
  // the limit itself is fine, and reversed edges are not duplicates
  CHECK(check(make_table(2, 0, bases(4), {{0, 1, 100000.0f}, {1, 0, -100000.0f}})).status == sg::Status::ok);
  CHECK(check(make_table(1, 5000, bases(2, 2000), {})).status == sg::Status::ok);
}

TEST_CASE("edge capacity: 8192 edges fit, 8193 are refused") {
  // 64 modules, complete graph within each side = 2 * 64 * 63 = 8064 edges, plus cross edges up to 8192
  std::vector<TestEdge> edges;
  for (int i = 0; i < 128 && edges.size() < 8192; ++i)
    for (int j = 0; j < 128 && edges.size() < 8192; ++j)
      if (i != j) edges.push_back({static_cast<uint8_t>(i), static_cast<uint8_t>(j), 0.5f});
  REQUIRE(edges.size() == 8192);
  CHECK(check(make_table(64, 0, bases(128), edges)).status == sg::Status::ok);
  edges.push_back({127, 0, 1.0f});  // (127, 0) is not among the first 8192 pairs
  const Checked c = check(make_table(64, 0, bases(128), edges));
  CHECK(c.status == sg::Status::table_capacity);
  CHECK(c.err.detail == 8);
}

TEST_CASE("compile sorts edges into rows by destination, keeping blob order inside a row") {
  const auto blob = make_table(2, 0, {10, 20, 30, 40}, {{2, 1, 1.0f}, {0, 3, 2.0f}, {3, 1, 3.0f}, {1, 0, 4.0f}});
  const Checked c = check(blob);
  REQUIRE(c.status == sg::Status::ok);
  auto t = std::make_unique<sg::GraphTable>();
  t->compile(blob.data(), blob.size(), c.info);
  CHECK(t->nodes() == 4);
  CHECK(t->edges() == 4);
  CHECK(t->base(2) == 30);
  CHECK(t->base(7) == 0);
  const uint16_t* row = t->row_begin();
  CHECK(row[0] == 0);
  CHECK(row[1] == 1);
  CHECK(row[2] == 3);
  CHECK(row[3] == 3);
  CHECK(row[4] == 4);
  CHECK(t->src()[0] == 1);
  CHECK(t->src()[1] == 2);
  CHECK(t->weight()[1] == 1.0f);
  CHECK(t->src()[2] == 3);
  CHECK(t->src()[3] == 0);
  CHECK(t->hash() == c.info.hash);
  t->clear();
  CHECK(t->nodes() == 0);
}
