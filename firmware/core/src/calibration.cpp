// Calibration curves: checks, the packed record, load and save.
#include "sg/calibration.hpp"

#include "sg/bytes.hpp"
#include "sg/fast_math.hpp"

namespace sg {
namespace {
constexpr uint8_t kRecordVersion = 1;
}

Status Calibration::load(Store& store) {
  size_t len = 0;
  const Status s = store.load(StoreKey::calibration, rec_, sizeof rec_, &len);
  if (s == Status::ok && len == sizeof rec_ && rec_[0] == kRecordVersion) return Status::ok;
  fill_bytes(rec_, 0, sizeof rec_);
  rec_[0] = kRecordVersion;  // every entry invalid
  return s == Status::not_found ? Status::ok : Status::store_error;
}

RequestResult Calibration::set(const proto::CalibSet& m, Store& store) {
  if (m.node >= kMaxNodes) return RequestResult::refused(Status::bad_field, m.node, "node outside MAX_NODES");
  if (!is_finite(m.c0) || !is_finite(m.c1) || !is_finite(m.c2)) {
    return RequestResult::refused(Status::bad_field, m.node, "calibration coefficient not finite");
  }
  if (m.cmp_min > m.cmp_max || m.cmp_max > kTop) {
    return RequestResult::refused(Status::bad_field, m.node, "bad comparator range");
  }
  uint8_t* e = rec_ + 1 + m.node * kEntryBytes;
  uint8_t old[kEntryBytes];
  copy_bytes(old, e, sizeof old);
  const float coef[3] = {m.c0, m.c1, m.c2};
  e[0] = 1;
  copy_bytes(e + 1, coef, sizeof coef);
  store_u16(e + 13, m.cmp_min);
  store_u16(e + 15, m.cmp_max);
  if (store.save(StoreKey::calibration, rec_, sizeof rec_) != Status::ok) {
    copy_bytes(e, old, sizeof old);
    return RequestResult::refused(Status::store_error, m.node, "could not store the calibration");
  }
  return RequestResult::done();
}

proto::CalibData Calibration::get(uint16_t node) const {
  const uint8_t* e = rec_ + 1 + node * kEntryBytes;
  proto::CalibData d;
  d.node = node;
  d.valid = e[0];
  float coef[3];
  copy_bytes(coef, e + 1, sizeof coef);
  d.c0 = coef[0];
  d.c1 = coef[1];
  d.c2 = coef[2];
  d.cmp_min = load_u16(e + 13);
  d.cmp_max = load_u16(e + 15);
  return d;
}

}  // namespace sg
