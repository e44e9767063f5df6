// Table staging: blob_[active_] holds the running table's blob (for
// table_read), the other buffer receives the next one. A committed table is
// compiled into the single GraphTable only at a tick boundary, so a tick
// never sees half of a table and a rejected table leaves the old one running.
#include "sg/bytes.hpp"
#include "sg/coordinator.hpp"

namespace sg {

const TableBlob* Coordinator::active_blob() const { return has_table_ ? &blob_[active_] : nullptr; }

TableBlob& Coordinator::staging_blob() { return blob_[active_ ^ 1u]; }

Status Coordinator::stage_commit(uint32_t hash) {
  TableBlob& b = staging_blob();
  if (staging_ != Staging::receiving) {
    nack_reason_ = "no table transfer in progress";
    return Status::bad_state;
  }
  if (b.len != expect_len_) {
    nack_reason_ = "table transfer incomplete";
    nack_detail_ = static_cast<uint16_t>(b.len > 0xFFFEu ? 0xFFFEu : b.len);
    return Status::bad_state;
  }
  staging_ = Staging::idle;  // from here on the transfer is finished, accepted or not
  if (hash != expect_hash_) {
    count(proto::Stat::tables_rejected);
    nack_reason_ = "commit hash differs from the announced hash";
    return Status::table_hash_mismatch;
  }
  TableError err;
  const Status s = validate_table(b.bytes, b.len, &seen_, &b.info, &err);
  if (s != Status::ok) {
    count(proto::Stat::tables_rejected);
    nack_detail_ = err.detail;
    nack_reason_ = err.reason;
    return s;
  }
  if (b.info.hash != expect_hash_) {
    count(proto::Stat::tables_rejected);
    nack_reason_ = "received bytes do not hash to the announced hash";
    return Status::table_hash_mismatch;
  }
  staging_ = Staging::pending;
  return Status::ok;
}

void Coordinator::apply_pending_table() {
  TableBlob& b = staging_blob();
  table_.compile(b.bytes, b.len, b.info);
  if (b.info.tick_period_us != 0) tick_period_us_ = b.info.tick_period_us;
  active_ ^= 1u;
  has_table_ = true;
  staging_ = Staging::idle;
  count(proto::Stat::tables_applied);
  // Learned links may name nodes the new table lacks; the law skips those.
}

}  // namespace sg
