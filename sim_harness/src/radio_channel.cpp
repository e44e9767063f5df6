#include "sg/sim/radio_channel.hpp"

#include <algorithm>
#include <cstring>

namespace sg::sim {

Status SimRadio::send(const uint8_t* frame, size_t len) { return channel_->transmit(endpoint_, frame, len); }

RadioDriverStats SimRadio::driver_stats() const { return channel_->driver_stats(endpoint_); }

Status SimRadio::receive(uint8_t* buf, size_t cap, size_t* len) { return channel_->take(endpoint_, buf, cap, len); }

RadioChannel::RadioChannel(size_t modules, const RadioParams& params, uint64_t seed, const uint64_t* now_us)
    : RadioChannel(modules, params, AirParams{}, seed, now_us) {}

RadioChannel::~RadioChannel() = default;

RadioChannel::RadioChannel(size_t modules, const RadioParams& params, const AirParams& air, uint64_t seed,
                           const uint64_t* now_us)
    : params_{params, params},
      now_us_(now_us),
      inbox_(modules + 1),
      inbox_overflow_(modules + 1, 0),
      cut_down_(modules, false),
      cut_up_(modules, false),
      silent_(modules + 1, false) {
  for (size_t e = 0; e <= modules; ++e) radios_.push_back(std::make_unique<SimRadio>(this, static_cast<uint32_t>(e)));
  for (size_t l = 0; l < 2 * modules; ++l) links_.push_back(Link{Rng(seed, RngStream::radio, static_cast<uint32_t>(l))});
  module_broadcast_ = params.module_broadcast;
  if (module_broadcast_) {
    // After the other links, so their streams stay the ones they always were.
    for (size_t m = 0; m < modules; ++m) {
      links_.push_back(Link{Rng(seed, RngStream::radio, static_cast<uint32_t>(2 * modules + m))});
    }
  }
  // Every capacity is taken here, once: the firmware's calls never make the channel allocate.
  for (Inbox& q : inbox_) q.ring.assign(std::max<size_t>(1, params.inbox_frames), 0);
  heap_capacity_ = kInFlightPerLink * links_.size();
  heap_.reserve(heap_capacity_);
  // A frame occupies one slot however many inboxes and deliveries point at it.
  size_t slots = params.inbox_frames * inbox_.size() + heap_capacity_ + links_.size() + 1;
  if (air.enabled) {
    air_ = std::make_unique<AirMedium>(modules + 1, air, seed, *now_us);
    slots += std::max<size_t>(1, air.queue_frames) * (modules + 1);
  }
  pool_.resize(slots);
  free_.reserve(slots);
  for (size_t i = slots; i > 0; --i) free_.push_back(static_cast<uint32_t>(i - 1));
}

void RadioChannel::set_params(const RadioParams& p) {
  params_[0] = params_[1] = p;
  held_release_us_ = 0;  // hold timeouts may have shrunk: look at every held frame again
}

void RadioChannel::set_params(Direction d, const RadioParams& p) {
  params_[static_cast<size_t>(d)] = p;
  held_release_us_ = 0;
}

void RadioChannel::set_cut(size_t module, bool c) {
  set_cut(module, Direction::down, c);
  set_cut(module, Direction::up, c);
}

void RadioChannel::set_cut(size_t module, Direction d, bool c) {
  if (module >= cut_down_.size()) return;
  (d == Direction::down ? cut_down_ : cut_up_)[module] = c;
}

void RadioChannel::set_silent(uint32_t endpoint, bool s) {
  if (endpoint >= silent_.size()) return;
  silent_[endpoint] = s;
  if (s && air_ != nullptr) air_->flush(endpoint, *this);  // a dead device's transmit queue is gone
}

RadioDriverStats RadioChannel::driver_stats(uint32_t endpoint) const {
  RadioDriverStats s;
  s.rx_overflow = inbox_overflow_[endpoint];
  if (air_ == nullptr) return s;
  const AirStats& a = air_->stats(endpoint);
  s.tx_dropped = static_cast<uint32_t>(a.refused);
  s.air_tx_us = static_cast<uint32_t>(a.tx_us);  // wraps, as every u32 counter does
  s.air_collisions = static_cast<uint32_t>(a.collisions);
  s.air_deferrals = static_cast<uint32_t>(a.deferrals);
  s.air_queue_max_us = a.queue_max_us;
  s.air_queue_mean_us = a.started == 0 ? 0 : static_cast<uint32_t>(a.queue_total_us / a.started);
  s.air_busy_ppm = air_->busy_ppm(*now_us_);
  return s;
}

void RadioChannel::clear_inbox(uint32_t endpoint) {
  if (endpoint >= inbox_.size()) return;
  Inbox& q = inbox_[endpoint];
  for (size_t i = 0; i < q.count; ++i) unref(q.ring[(q.head + i) % q.ring.size()]);
  q.head = q.count = 0;
}

bool RadioChannel::store_frame(const uint8_t* data, size_t len, uint32_t* index) {
  if (free_.empty()) return false;
  const uint32_t i = free_.back();
  free_.pop_back();
  Slot& s = pool_[i];
  s.frame.len = static_cast<uint16_t>(len);
  s.refs = 0;
  std::memcpy(s.frame.data, data, len);
  *index = i;
  return true;
}

void RadioChannel::unref(uint32_t frame) {
  if (--pool_[frame].refs == 0) free_.push_back(frame);
}

Status RadioChannel::transmit(uint32_t src, const uint8_t* frame, size_t len) {
  if (frame == nullptr || len == 0 || len > kMaxFrame) {
    ++stats_.oversize;
    return Status::bad_length;
  }
  if (silent_[src]) {
    ++stats_.silenced;  // a powered-off device sends nothing, and nothing it did is counted as sent
    return Status::ok;
  }
  ++stats_.sent;
  if (observer != nullptr) observer->on_send(src, frame, len);
  uint32_t f = 0;
  if (!store_frame(frame, len, &f)) {
    ++stats_.overflow;
    return Status::ok;  // lost in the air, as far as the sender can tell
  }
  pool_[f].refs = 1;  // held by this call (or the sender's queue) until every link has taken its reference
  if (air_ != nullptr) {
    air_->advance(*now_us_, *this);
    if (!air_->enqueue(src, f, len, *now_us_)) {
      ++stats_.refused;
      unref(f);
      return Status::busy;  // as esp_now_send refuses when its buffers are full
    }
    return Status::ok;
  }
  fan_out(src, f, *now_us_);
  unref(f);
  return Status::ok;
}

void RadioChannel::fan_out(uint32_t src, uint32_t f, uint64_t at_us) {
  if (src == 0) {
    for (uint32_t m = 0; m < cut_down_.size(); ++m) send_on_link(2 * m, m + 1, f, at_us);
  } else {
    send_on_link(2 * (src - 1) + 1, 0, f, at_us);
    if (!module_broadcast_ || !peers_on_) return;
    const uint32_t n = static_cast<uint32_t>(cut_down_.size());
    for (uint32_t m = 0; m < n; ++m) {
      if (m + 1 == src) continue;
      if (cut_up_[src - 1]) {
        ++stats_.cut;  // the sender's transmit side is cut: no peer hears it either
        continue;
      }
      send_on_link(2 * n + m, m + 1, f, at_us);
    }
  }
}

void RadioChannel::on_air_end(uint32_t src, uint32_t frame, uint64_t end_us, bool collided) {
  if (collided) {
    ++stats_.collided;
  } else {
    fan_out(src, frame, end_us);
  }
  unref(frame);  // the sender's queue entry
}

bool RadioChannel::lose(Link& l, const RadioParams& p) {
  const double loss = p.loss;
  if (loss <= 0) return false;
  if (loss >= 1) return true;
  // Independent loss already has mean burst length 1/(1-p); longer bursts need the two-state model.
  if (p.burst_len <= 1.0 / (1.0 - loss)) return l.rng.chance(loss);
  const double p_bad_to_good = 1.0 / p.burst_len;
  const double p_good_to_bad = loss * p_bad_to_good / (1.0 - loss);  // keeps the stationary P(bad) at `loss`
  l.bad = l.bad ? !l.rng.chance(p_bad_to_good) : l.rng.chance(p_good_to_bad);
  return l.bad;
}

void RadioChannel::send_on_link(uint32_t link, uint32_t dst, uint32_t frame, uint64_t at_us) {
  const size_t module = module_of_link(link);
  const Direction dir = direction_of_link(link);
  const bool link_cut = dir == Direction::down ? cut_down_[module] : cut_up_[module];
  const bool peer_link = link >= 2 * cut_down_.size();  // a stalled coordinator is not on it
  if (link_cut || (coordinator_cut_ && !peer_link)) {
    ++stats_.cut;
    return;
  }
  const RadioParams& p = params_[static_cast<size_t>(dir)];
  if (p.ideal) {
    push_inbox(dst, frame, true);
    return;
  }
  Link& l = links_[link];
  // The random draws happen in a fixed order per link whatever the outcome: determinism.
  const bool lost = lose(l, p);
  const double jitter = l.rng.uniform(-1.0, 1.0) * p.jitter_us;
  const bool dup = l.rng.chance(p.duplicate);
  const double dup_extra = l.rng.uniform(50.0, 500.0);
  const bool hold = l.rng.chance(p.reorder);
  if (lost) {
    ++stats_.lost;
    return;
  }
  const double lat = std::max(0.0, static_cast<double>(p.latency_us) + jitter);
  Delivery d{at_us + static_cast<uint64_t>(lat), order_++, dst, frame};
  if (l.has_held) {
    // The held frame is overtaken by this one: deliver it just after.
    l.has_held = false;
    --held_count_;
    Delivery h = l.held;
    h.due_us = std::max(h.due_us, d.due_us + 1);
    if (!schedule(h)) unref(h.frame);  // its reference was taken when it was held
  }
  if (dup) {
    ++stats_.duplicated;
    Delivery c = d;
    c.order = order_++;
    c.due_us += static_cast<uint64_t>(dup_extra);
    ++pool_[frame].refs;
    if (!schedule(c)) unref(frame);
  }
  ++pool_[frame].refs;
  if (hold) {
    ++stats_.reordered;
    l.has_held = true;
    ++held_count_;
    l.held_since_us = at_us;
    l.held = d;
    held_release_us_ = std::min(held_release_us_, l.held_since_us + hold_timeout_of(link));
    return;
  }
  if (!schedule(d)) unref(frame);
}

bool RadioChannel::schedule(Delivery d) {
  if (heap_.size() >= heap_capacity_) {
    ++stats_.overflow;
    return false;
  }
  heap_.push_back(d);
  std::push_heap(heap_.begin(), heap_.end(), Later{});
  return true;
}

void RadioChannel::push_inbox(uint32_t dst, uint32_t frame, bool filtered_path) {
  if (delivery_cut(dst)) {
    ++stats_.cut;
    return;
  }
  if (silent_[dst]) {
    ++stats_.silenced;
    return;
  }
  if (filtered_path && filter && filter(dst, pool_[frame].frame)) {
    ++stats_.filtered;
    return;
  }
  Inbox& q = inbox_[dst];
  // A module's inbox takes downlink frames, the coordinator's uplink frames.
  const size_t limit = std::min(q.ring.size(), params_[dst == 0 ? 1 : 0].inbox_frames);
  if (q.count >= limit) {
    ++stats_.overflow;
    ++inbox_overflow_[dst];
    return;
  }
  ++pool_[frame].refs;
  q.ring[(q.head + q.count) % q.ring.size()] = frame;
  ++q.count;
  ++stats_.delivered;
}

void RadioChannel::inject(uint32_t dst, const uint8_t* frame, size_t len) {
  if (dst >= inbox_.size() || frame == nullptr || len == 0 || len > kMaxFrame) return;
  uint32_t f = 0;
  if (!store_frame(frame, len, &f)) {
    ++stats_.overflow;
    return;
  }
  pool_[f].refs = 1;
  push_inbox(dst, f, false);
  unref(f);
}

void RadioChannel::deliver_due() {
  const uint64_t now = *now_us_;
  if (air_ != nullptr) air_->advance(now, *this);
  // Held frames are looked at only once the earliest of their timeouts has
  // come (the scan over every link on every physics step was a tenth of the
  // emulator's time); the scan itself is unchanged, in link order.
  if (held_count_ > 0 && now >= held_release_us_) {
    uint64_t next = UINT64_MAX;
    for (uint32_t i = 0; i < links_.size(); ++i) {
      Link& l = links_[i];
      if (!l.has_held) continue;
      const uint64_t release = l.held_since_us + hold_timeout_of(i);
      if (now >= release) {
        l.has_held = false;
        --held_count_;
        Delivery h = l.held;
        h.due_us = now;
        if (!schedule(h)) unref(h.frame);
      } else {
        next = std::min(next, release);
      }
    }
    held_release_us_ = next;
  }
  while (!heap_.empty() && heap_.front().due_us <= now) {
    std::pop_heap(heap_.begin(), heap_.end(), Later{});
    const Delivery d = heap_.back();
    heap_.pop_back();
    push_inbox(d.dst, d.frame, true);
    unref(d.frame);
  }
}

uint64_t RadioChannel::next_due_us() const {
  uint64_t t = heap_.empty() ? UINT64_MAX : heap_.front().due_us;
  if (air_ != nullptr) t = std::min(t, air_->next_event_us());
  if (held_count_ > 0) {
    for (uint32_t i = 0; i < links_.size(); ++i) {
      if (links_[i].has_held) t = std::min(t, links_[i].held_since_us + hold_timeout_of(i));
    }
  }
  return t;
}

Status RadioChannel::take(uint32_t endpoint, uint8_t* buf, size_t cap, size_t* len) {
  Inbox& q = inbox_[endpoint];
  if (q.count == 0) return Status::not_found;
  const uint32_t fi = q.ring[q.head];
  q.head = (q.head + 1) % q.ring.size();
  --q.count;
  const RadioFrame& f = pool_[fi].frame;
  if (observer != nullptr) observer->on_take(endpoint, f);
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
