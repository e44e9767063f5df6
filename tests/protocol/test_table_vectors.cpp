// The device's table validator against protocol/vectors/tables.json. The host
// validator reads the same file (tests/protocol/test_table_vectors.py), so the
// two cannot drift apart: a blob one accepts and the other refuses, or a
// different status or item, fails one of the two suites.
#include <doctest/doctest.h>

#include <memory>

#include "common.hpp"
#include "sg/crc32c.hpp"
#include "sg/graph_table.hpp"

using namespace sg;

namespace {

struct Verdict {
  Status status;
  TableError err;
  TableInfo info;
};

Verdict judge(const std::vector<uint8_t>& blob) {
  // EdgeSeen is 2 KiB: keep it off the test's stack like the core keeps it in the coordinator.
  auto seen = std::make_unique<EdgeSeen>();
  Verdict v{};
  v.status = validate_table(blob.empty() ? nullptr : blob.data(), blob.size(), seen.get(), &v.info, &v.err);
  return v;
}

}  // namespace

TEST_CASE("valid tables from the shared set are accepted with their modules, tick, edges and hash") {
  const json::Value doc = pt::load("tables.json");
  const json::Value& vs = doc["valid"];
  REQUIRE(vs.size() > 0);
  for (size_t i = 0; i < vs.size(); ++i) {
    const json::Value& t = vs[i];
    CAPTURE(t["name"].str());
    const auto blob = json::hex(t["blob"].str());
    const Verdict v = judge(blob);
    REQUIRE(v.status == Status::ok);
    CHECK(v.info.modules == t["modules"].u64());
    CHECK(v.info.tick_period_us == t["tick_period_us"].u64());
    CHECK(v.info.edge_count == t["edges"].size());
    CHECK(v.info.hash == t["hash"].u64());
    CHECK(v.info.hash == crc32c(blob.data(), blob.size()));
  }
}

TEST_CASE("invalid tables from the shared set are refused with their status and offending item") {
  const json::Value doc = pt::load("tables.json");
  const json::Value& vs = doc["invalid"];
  REQUIRE(vs.size() > 0);
  for (size_t i = 0; i < vs.size(); ++i) {
    const json::Value& t = vs[i];
    CAPTURE(t["name"].str());
    const Verdict v = judge(json::hex(t["blob"].str()));
    CHECK(std::string(status_name(v.status)) == t["status"].str());
    CHECK(v.err.status == v.status);
    const uint16_t want_detail = t["detail"].is_null() ? kNoDetail : static_cast<uint16_t>(t["detail"].u64());
    CHECK(v.err.detail == want_detail);
  }
}
