#include "sg/sim/sim_devices.hpp"

#include <cstring>

#include "sg/proto/messages.hpp"

namespace sg::sim {

uint64_t SimClock::to_world_us(uint64_t device_us) const {
  const int64_t since_power_on = static_cast<int64_t>(device_us) - static_cast<int64_t>(power_on_us_);
  if (drift_ppb_ == 0 || since_power_on <= 0) {
    const int64_t w = static_cast<int64_t>(device_us) - offset_us_;
    return w > 0 ? static_cast<uint64_t>(w) : 0;
  }
  // The clock is monotonic in world time: start from the real-valued inverse
  // and move to the first world microsecond that shows device_us or more.
  const uint64_t x = static_cast<uint64_t>(since_power_on);
  uint64_t e = static_cast<uint64_t>(static_cast<long double>(x) * 1e9L / (1e9L + drift_ppb_));
  while (drifted(e) < x) ++e;
  while (e > 0 && drifted(e - 1) >= x) --e;
  return boot_world_us_ + e;
}

Status SimPwm::set_comparator(Side side, uint16_t cmp) {
  if (cmp > proto::kTop) {
    ++rejected_;
    return Status::bad_field;
  }
  cmp_[side == Side::left ? 0 : 1] = cmp;
  ++writes_;
  return Status::ok;
}

SimStore::SimStore() : SimStore(nullptr, 0) {}

SimStore::SimStore(PowerCutPlan* plan, int device) : plan_(plan), device_(device) {
  for (Record& r : records_) r.data.reserve(kMaxRecord);
  staging_.reserve(kMaxRecord);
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
  if (!powered_ || fail_all_) return Status::store_error;
  if (fail_next_) {
    fail_next_ = false;
    return Status::store_error;
  }
  size_t keep = len;
  bool cut = false;
  if (plan_ != nullptr && plan_->saves++ == plan_->cut_at) {
    // Power fails during this write: the device is dead from here on.
    powered_ = false;
    plan_->cut_device = device_;
    if (!plan_->torn) return Status::store_error;  // an atomic store keeps the old value
    keep = len / 2;
    cut = true;
  }
  // Build the new record completely before swapping it in: a reader never sees half of it
  // (unless the plan tore this write on purpose). Both buffers keep their reserved capacity.
  staging_.assign(data, data + keep);
  records_[k].data.swap(staging_);
  records_[k].present = true;
  if (cut) return Status::store_error;
  ++saves_;
  return Status::ok;
}

void SimStore::erase(StoreKey key) {
  const size_t k = static_cast<size_t>(key);
  if (k >= records_.size()) return;
  records_[k].present = false;
  records_[k].data.clear();
}

size_t MemorySerial::read(uint8_t* buf, size_t cap) {
  size_t n = 0;
  while (n < cap && !in.empty()) {
    buf[n++] = in.front();
    in.pop_front();
  }
  return n;
}

Status MemorySerial::write(const uint8_t* data, size_t len) {
  out.insert(out.end(), data, data + len);
  return Status::ok;
}

}  // namespace sg::sim
