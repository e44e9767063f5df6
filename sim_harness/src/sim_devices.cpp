#include "sg/sim/sim_devices.hpp"

#include <cstring>

#include "sg/proto/messages.hpp"

namespace sg::sim {

Status SimPwm::set_comparator(Side side, uint16_t cmp) {
  if (cmp > proto::kTop) {
    ++rejected_;
    return Status::bad_field;
  }
  cmp_[side == Side::left ? 0 : 1] = cmp;
  return Status::ok;
}

double SimPwm::duty(Side side) const {
  return static_cast<double>(comparator(side)) / static_cast<double>(proto::kTop);
}

Status SimStore::load(StoreKey key, uint8_t* buf, size_t cap, size_t* len) {
  const size_t k = static_cast<size_t>(key);
  if (k >= records_.size() || !records_[k].present) return Status::not_found;
  const Record& r = records_[k];
  if (r.data.size() > cap) return Status::buffer_too_small;
  if (!r.data.empty()) std::memcpy(buf, r.data.data(), r.data.size());
  *len = r.data.size();
  return Status::ok;
}

Status SimStore::save(StoreKey key, const uint8_t* data, size_t len) {
  const size_t k = static_cast<size_t>(key);
  if (k >= records_.size() || len > kMaxRecord || (len > 0 && data == nullptr)) return Status::store_error;
  if (fail_next_) {
    fail_next_ = false;
    return Status::store_error;
  }
  // Build the new record completely before swapping it in: a reader never sees half of it.
  Record next;
  next.present = true;
  next.data.assign(data, data + len);
  records_[k].data.swap(next.data);
  records_[k].present = true;
  ++saves_;
  return Status::ok;
}

}  // namespace sg::sim
