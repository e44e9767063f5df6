// The classic ESP32 profile holds half the protocol's edges. A table that
// fits is accepted; one edge more is refused as table_capacity before any
// state changes, and the blob buffer is sized for the smaller capacity.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <memory>
#include <string>
#include <vector>

#include "sg/capacity.hpp"
#include "sg/graph_table.hpp"
#include "sg/law_engine.hpp"
#include "table_builder.hpp"

namespace {

// `count` distinct directed edges among 128 nodes (64 modules).
std::vector<sgtest::TestEdge> distinct_edges(size_t count) {
  std::vector<sgtest::TestEdge> edges;
  for (size_t dst = 0; dst < sg::kMaxNodes && edges.size() < count; ++dst) {
    for (size_t src = 0; src < sg::kMaxNodes && edges.size() < count; ++src) {
      if (src != dst) edges.push_back({static_cast<uint8_t>(src), static_cast<uint8_t>(dst), 1.0f});
    }
  }
  return edges;
}

sg::Status validate(const std::vector<uint8_t>& blob, sg::TableError* err) {
  auto seen = std::make_unique<sg::EdgeSeen>();
  sg::TableInfo info{};
  return sg::validate_table(blob.data(), blob.size(), seen.get(), &info, err);
}

}  // namespace

TEST_CASE("the classic ESP32 profile holds 4096 edges and says so") {
  CHECK(std::string(sg::capacity::kActive.chip) == "esp32");
  CHECK(sg::kMaxEdges == 4096);
  CHECK(sg::kMaxEdges < sg::proto::kMaxEdges);
  CHECK(sizeof(sg::TableBlob::bytes) == sg::kTableHeaderBytes + 2 * sg::kMaxNodes + sg::kTableEdgeBytes * 4096);
}

TEST_CASE("a table at the chip's capacity is accepted, one edge more is refused as table_capacity") {
  const std::vector<uint16_t> bases(sg::kMaxNodes, 1000);
  sg::TableError err{};
  const auto fits = sgtest::make_table(64, 0, bases, distinct_edges(sg::kMaxEdges));
  CHECK(validate(fits, &err) == sg::Status::ok);

  const auto too_big = sgtest::make_table(64, 0, bases, distinct_edges(sg::kMaxEdges + 1));
  CHECK(validate(too_big, &err) == sg::Status::table_capacity);
  CHECK(err.status == sg::Status::table_capacity);
}

TEST_CASE("a chip with an FPU runs the float law and holds no integer law") {
  CHECK(sg::capacity::kActive.law == sg::LawArithmetic::float32);
  sg::LawEngine engine;
  CHECK(engine.set_arithmetic(sg::LawArithmetic::fixed_q14) == sg::Status::unsupported);
  CHECK(engine.arithmetic() == sg::LawArithmetic::float32);
  CHECK(engine.set_compare(true) == sg::Status::unsupported);
  CHECK(engine.set_arithmetic(sg::LawArithmetic::float32) == sg::Status::ok);
  CHECK(sizeof(sg::LawEngine) < sizeof(sg::FixedLaw));  // the integer weights are not there
}
