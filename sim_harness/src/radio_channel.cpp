#include "sg/sim/radio_channel.hpp"

#include <algorithm>
#include <cstring>

namespace sg::sim {
namespace {
constexpr uint64_t kHoldTimeoutUs = 200000;
}

Status SimRadio::send(const uint8_t* frame, size_t len) { return channel_->transmit(endpoint_, frame, len); }

Status SimRadio::receive(uint8_t* buf, size_t cap, size_t* len) { return channel_->take(endpoint_, buf, cap, len); }

RadioChannel::RadioChannel(size_t modules, const RadioParams& params, uint64_t seed, const uint64_t* now_us)
    : params_(params), now_us_(now_us), inbox_(modules + 1), cut_(modules, false) {
  for (size_t e = 0; e <= modules; ++e) radios_.push_back(std::make_unique<SimRadio>(this, static_cast<uint32_t>(e)));
  for (size_t l = 0; l < 2 * modules; ++l) links_.push_back(Link{Rng(seed, RngStream::radio, static_cast<uint32_t>(l))});
}

void RadioChannel::set_params(const RadioParams& p) { params_ = p; }

void RadioChannel::set_cut(size_t module, bool c) {
  if (module < cut_.size()) cut_[module] = c;
}

void RadioChannel::clear_inbox_of_module(size_t module) {
  if (module + 1 >= inbox_.size()) return;
  for (uint32_t f : inbox_[module + 1]) unref(f);
  inbox_[module + 1].clear();
}

void RadioChannel::clear_inbox_of_coordinator() {
  for (uint32_t f : inbox_[0]) unref(f);
  inbox_[0].clear();
}

uint32_t RadioChannel::store_frame(const uint8_t* data, size_t len) {
  uint32_t i;
  if (!free_.empty()) {
    i = free_.back();
    free_.pop_back();
  } else {
    i = static_cast<uint32_t>(pool_.size());
    pool_.emplace_back();
  }
  Frame& f = pool_[i];
  f.len = static_cast<uint16_t>(len);
  f.refs = 0;
  std::memcpy(f.data, data, len);
  return i;
}

void RadioChannel::unref(uint32_t frame) {
  if (--pool_[frame].refs == 0) free_.push_back(frame);
}

Status RadioChannel::transmit(uint32_t src, const uint8_t* frame, size_t len) {
  if (frame == nullptr || len == 0 || len > kMaxFrame) {
    ++stats_.oversize;
    return Status::bad_length;
  }
  ++stats_.sent;
  const uint32_t f = store_frame(frame, len);
  pool_[f].refs = 1;  // held by this call until every link has taken its reference
  if (src == 0) {
    for (uint32_t m = 0; m < cut_.size(); ++m) send_on_link(2 * m, m + 1, f);
  } else {
    send_on_link(2 * (src - 1) + 1, 0, f);
  }
  unref(f);
  return Status::ok;
}

bool RadioChannel::lose(Link& l) {
  const double p = params_.loss;
  if (p <= 0) return false;
  if (p >= 1) return true;
  // Independent loss already has mean burst length 1/(1-p); longer bursts need the two-state model.
  if (params_.burst_len <= 1.0 / (1.0 - p)) return l.rng.chance(p);
  const double p_bad_to_good = 1.0 / params_.burst_len;
  const double p_good_to_bad = p * p_bad_to_good / (1.0 - p);
  l.bad = l.bad ? !l.rng.chance(p_bad_to_good) : l.rng.chance(p_good_to_bad);
  return l.bad;
}

void RadioChannel::send_on_link(uint32_t link, uint32_t dst, uint32_t frame) {
  const uint32_t module_endpoint = (link / 2) + 1;
  if (endpoint_cut(module_endpoint) || coordinator_cut_) {
    ++stats_.cut;
    return;
  }
  if (params_.ideal) {
    push_inbox(dst, frame);
    return;
  }
  Link& l = links_[link];
  // The random draws happen in a fixed order per link whatever the outcome: determinism.
  const bool lost = lose(l);
  const double jitter = l.rng.uniform(-1.0, 1.0) * params_.jitter_us;
  const bool dup = l.rng.chance(params_.duplicate);
  const double dup_extra = l.rng.uniform(50.0, 500.0);
  const bool hold = l.rng.chance(params_.reorder);
  if (lost) {
    ++stats_.lost;
    return;
  }
  const double lat = std::max(0.0, static_cast<double>(params_.latency_us) + jitter);
  Delivery d{*now_us_ + static_cast<uint64_t>(lat), order_++, dst, frame};
  if (l.has_held) {
    // The held frame is overtaken by this one: deliver it just after.
    l.has_held = false;
    --held_count_;
    Delivery h = l.held;
    h.due_us = std::max(h.due_us, d.due_us + 1);
    schedule(h);  // its reference was taken when it was held
  }
  if (dup) {
    ++stats_.duplicated;
    Delivery c = d;
    c.order = order_++;
    c.due_us += static_cast<uint64_t>(dup_extra);
    ++pool_[frame].refs;
    schedule(c);
  }
  ++pool_[frame].refs;
  if (hold) {
    ++stats_.reordered;
    l.has_held = true;
    ++held_count_;
    l.held_since_us = *now_us_;
    l.held = d;
    return;
  }
  schedule(d);
}

void RadioChannel::schedule(Delivery d) {
  heap_.push_back(d);
  std::push_heap(heap_.begin(), heap_.end(), Later{});
}

void RadioChannel::push_inbox(uint32_t dst, uint32_t frame) {
  if (endpoint_cut(dst)) {
    ++stats_.cut;
    return;
  }
  auto& q = inbox_[dst];
  if (q.size() >= params_.inbox_frames) {
    ++stats_.overflow;
    return;
  }
  ++pool_[frame].refs;
  q.push_back(frame);
  ++stats_.delivered;
}

void RadioChannel::deliver_due() {
  const uint64_t now = *now_us_;
  if (held_count_ > 0) {
    for (Link& l : links_) {
      if (l.has_held && now >= l.held_since_us + kHoldTimeoutUs) {
        l.has_held = false;
        --held_count_;
        Delivery h = l.held;
        h.due_us = now;
        schedule(h);
      }
    }
  }
  while (!heap_.empty() && heap_.front().due_us <= now) {
    std::pop_heap(heap_.begin(), heap_.end(), Later{});
    const Delivery d = heap_.back();
    heap_.pop_back();
    push_inbox(d.dst, d.frame);
    unref(d.frame);
  }
}

uint64_t RadioChannel::next_due_us() const {
  uint64_t t = heap_.empty() ? UINT64_MAX : heap_.front().due_us;
  if (held_count_ > 0) {
    for (const Link& l : links_) {
      if (l.has_held) t = std::min(t, l.held_since_us + kHoldTimeoutUs);
    }
  }
  return t;
}

Status RadioChannel::take(uint32_t endpoint, uint8_t* buf, size_t cap, size_t* len) {
  auto& q = inbox_[endpoint];
  if (q.empty()) return Status::not_found;
  const uint32_t fi = q.front();
  q.pop_front();
  const Frame& f = pool_[fi];
  Status s = Status::ok;
  if (f.len > cap) {
    s = Status::buffer_too_small;
  } else {
    std::memcpy(buf, f.data, f.len);
    *len = f.len;
  }
  unref(fi);
  return s;
}

}  // namespace sg::sim
