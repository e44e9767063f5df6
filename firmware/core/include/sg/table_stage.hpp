// Graph-table staging on the coordinator: two blob buffers, the running
// table's (kept for table_read) and the one receiving the next table. A
// committed table is compiled into the single GraphTable only at a tick
// boundary (apply_pending), so a tick never sees half of a table and a
// rejected table leaves the old one running. Every refusal changes nothing
// and says why (RequestResult, sent as a nack).
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/graph_table.hpp"
#include "sg/request_result.hpp"
#include "sg/stat_counters.hpp"

namespace sg {

class TableStage {
 public:
  enum class Phase : uint8_t {
    idle,       ///< no transfer; the running table (if any) stays
    receiving,  ///< between table_begin and table_commit
    pending,    ///< committed or re-based, applied at the next tick
  };

  RequestResult begin(uint32_t total_len, uint32_t hash);
  RequestResult chunk(uint32_t offset, const uint8_t* data, size_t n);
  /// Validates the received blob; table counts tables_rejected.
  RequestResult commit(uint32_t hash, StatCounters& stats);
  /// Drops an unfinished transfer (a pending table stays pending).
  void abort();
  /// Drops a pending table (its push was aborted); the running one stays.
  void drop_pending() {
    if (phase_ == Phase::pending) phase_ = Phase::idle;
  }
  /// New base comparators for nodes first..first+n-1 of the pending table,
  /// or of a copy of the running one.
  RequestResult set_bases(uint16_t first, const uint16_t* bases, size_t n);
  /// At a tick boundary: compiles a pending table into *table and takes its
  /// tick period. False when nothing was pending.
  bool apply_pending(GraphTable* table, uint32_t* tick_period_us, StatCounters& stats);

  Phase phase() const { return phase_; }
  bool pending() const { return phase_ == Phase::pending; }
  /// The running table's blob, nullptr before the first table.
  const TableBlob* active() const { return has_table_ ? &blob_[active_] : nullptr; }
  /// The committed table waiting for its tick boundary, nullptr if none.
  const TableBlob* pending_blob() const { return phase_ == Phase::pending ? &blob_[active_ ^ 1u] : nullptr; }

 private:
  TableBlob& staging() { return blob_[active_ ^ 1u]; }

  TableBlob blob_[2];
  uint8_t active_ = 0;
  bool has_table_ = false;
  Phase phase_ = Phase::idle;
  uint32_t expect_len_ = 0;
  uint32_t expect_hash_ = 0;
  EdgeSeen seen_;
};

}  // namespace sg
