// The coordinator's calibration curves, one packed entry per node, kept in
// RAM exactly as the Store record holds them (so a save is one write).
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/hal.hpp"
#include "sg/proto/messages.hpp"
#include "sg/request_result.hpp"

namespace sg {

class Calibration {
 public:
  /// Loads the record. A missing one gives every curve invalid (ok); a
  /// corrupt one too, but returns store_error so that the owner can say so.
  [[nodiscard]] Status load(Store& store);
  /// Stores one node's curve; a refused or unsaved value leaves the old one.
  RequestResult set(const proto::CalibSet& m, Store& store);
  /// The node's curve (valid = 0 when none was set). node < kMaxNodes.
  proto::CalibData get(uint16_t node) const;

 private:
  static constexpr size_t kEntryBytes = 17;  // valid u8, c0 c1 c2 f32, cmp_min cmp_max u16
  static constexpr size_t kRecordBytes = 1 + kMaxNodes * kEntryBytes;
  static_assert(kRecordBytes <= kMaxStoreRecordBytes, "calibration record must fit every Store");

  uint8_t rec_[kRecordBytes] = {};  // [0] is the record version
};

}  // namespace sg
