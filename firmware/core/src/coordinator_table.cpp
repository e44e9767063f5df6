// TableStage: the graph-table transfer requests and the swap at a tick.
#include "sg/bytes.hpp"
#include "sg/table_stage.hpp"

namespace sg {

RequestResult TableStage::begin(uint32_t total_len, uint32_t hash) {
  if (phase_ == Phase::pending) {
    return RequestResult::refused(Status::busy, kNoDetail, "a committed table waits for the next tick");
  }
  if (total_len > kMaxTableBlob) {
    return RequestResult::refused(Status::table_capacity, kNoDetail, "table larger than this device holds");
  }
  if (total_len < kTableHeaderBytes) {
    return RequestResult::refused(Status::table_bad_format, kNoDetail, "table shorter than its header");
  }
  phase_ = Phase::receiving;
  expect_len_ = total_len;
  expect_hash_ = hash;
  staging().len = 0;
  return RequestResult::done();
}

RequestResult TableStage::chunk(uint32_t offset, const uint8_t* data, size_t n) {
  if (phase_ != Phase::receiving) return RequestResult::refused(Status::bad_state, kNoDetail, "chunk without table_begin");
  TableBlob& b = staging();
  if (offset != b.len) {
    return RequestResult::refused(Status::table_bad_offset, kNoDetail, "chunk offset is not the next byte");
  }
  if (offset + n > expect_len_) {
    return RequestResult::refused(Status::table_bad_offset, kNoDetail, "chunk past the announced length");
  }
  copy_bytes(b.bytes + b.len, data, n);
  b.len += n;
  return RequestResult::done();
}

RequestResult TableStage::commit(uint32_t hash, StatCounters& stats) {
  TableBlob& b = staging();
  if (phase_ != Phase::receiving) {
    return RequestResult::refused(Status::bad_state, kNoDetail, "no table transfer in progress");
  }
  if (b.len != expect_len_) {
    return RequestResult::refused(Status::bad_state, static_cast<uint16_t>(b.len > 0xFFFEu ? 0xFFFEu : b.len),
                                  "table transfer incomplete");
  }
  phase_ = Phase::idle;  // from here on the transfer is finished, accepted or not
  if (hash != expect_hash_) {
    stats.count(proto::Stat::tables_rejected);
    return RequestResult::refused(Status::table_hash_mismatch, kNoDetail, "commit hash differs from the announced hash");
  }
  TableError err;
  const Status s = validate_table(b.bytes, b.len, &seen_, &b.info, &err);
  if (s != Status::ok) {
    stats.count(proto::Stat::tables_rejected);
    return RequestResult::refused(s, err.detail, err.reason);
  }
  if (b.info.hash != expect_hash_) {
    stats.count(proto::Stat::tables_rejected);
    return RequestResult::refused(Status::table_hash_mismatch, kNoDetail,
                                  "received bytes do not hash to the announced hash");
  }
  phase_ = Phase::pending;
  return RequestResult::done();
}

void TableStage::abort() {
  if (phase_ == Phase::receiving) phase_ = Phase::idle;
}

RequestResult TableStage::set_bases(uint16_t first, const uint16_t* bases, size_t n) {
  if (phase_ == Phase::receiving) return RequestResult::refused(Status::busy, kNoDetail, "a table transfer is in progress");
  const bool was_pending = phase_ == Phase::pending;
  TableBlob& dst = staging();
  const TableBlob* src = was_pending ? &dst : active();
  if (src == nullptr) return RequestResult::refused(Status::not_found, kNoDetail, "no table to change");
  const size_t nodes = 2u * src->info.modules;
  if (first + n > nodes) {
    return RequestResult::refused(Status::bad_field, static_cast<uint16_t>(nodes > first ? nodes : first),
                                  "node outside the table");
  }
  for (size_t k = 0; k < n; ++k) {
    if (bases[k] > kTop) {
      return RequestResult::refused(Status::table_bad_comparator, static_cast<uint16_t>(first + k),
                                    "base comparator above TOP");
    }
  }
  if (!was_pending) {
    copy_bytes(dst.bytes, src->bytes, src->len);
    dst.len = src->len;
  }
  for (size_t k = 0; k < n; ++k) store_u16(dst.bytes + kTableHeaderBytes + 2u * (first + k), bases[k]);
  TableError err;
  if (validate_table(dst.bytes, dst.len, &seen_, &dst.info, &err) != Status::ok) {
    phase_ = Phase::idle;  // cannot happen for a table that was valid; never apply it
    return RequestResult::refused(err.status, err.detail, err.reason);
  }
  phase_ = Phase::pending;
  return RequestResult::done();
}

bool TableStage::apply_pending(GraphTable* table, uint32_t* tick_period_us, StatCounters& stats) {
  if (phase_ != Phase::pending) return false;
  TableBlob& b = staging();
  table->compile(b.bytes, b.len, b.info);
  if (b.info.tick_period_us != 0) *tick_period_us = b.info.tick_period_us;
  active_ ^= 1u;
  has_table_ = true;
  phase_ = Phase::idle;
  stats.count(proto::Stat::tables_applied);
  // Learned links may name nodes the new table lacks; the law skips those.
  return true;
}

}  // namespace sg
