#include "sg/sim/air_medium.hpp"

#include <algorithm>

namespace sg::sim {

AirMedium::AirMedium(size_t endpoints, const AirParams& params, uint64_t seed, uint64_t start_us)
    : params_(params), timing_(phy_timing(params.phy)), start_us_(start_us) {
  stations_.reserve(endpoints);
  for (size_t e = 0; e < endpoints; ++e) {
    stations_.push_back(Station{Rng(seed, RngStream::air, static_cast<uint32_t>(e)), {}, 0, 0, Mac::empty, 0, 0, 0, {}});
    stations_.back().ring.resize(std::max<size_t>(1, params.queue_frames));
  }
}

bool AirMedium::enqueue(uint32_t src, uint32_t frame, size_t len, uint64_t now_us) {
  Station& s = stations_[src];
  if (s.count >= s.ring.size()) {
    ++s.stats.refused;
    return false;
  }
  Entry e;
  e.frame = frame;
  e.air_us = frame_airtime_us(params_.phy, len);
  // The draw is made for every frame, whatever follows: determinism.
  const uint64_t spread = params_.send_spread_us > 0 ? s.rng.below(params_.send_spread_us) : 0;
  e.ready_us = now_us + spread;
  s.ring[(s.head + s.count) % s.ring.size()] = e;
  ++s.count;
  on_event(s, Event::queued, now_us);
  settle_at_us_ = std::min(settle_at_us_, e.ready_us + 1);
  return true;
}

void AirMedium::plan(Station& s) {
  // The countdown runs on the slot grid that starts DIFS after the medium went idle.
  uint64_t from = idle_from_us_ + timing_.difs_us;
  const uint64_t ready = s.front().ready_us;
  if (ready > from) from += (ready - from + timing_.slot_us - 1) / timing_.slot_us * timing_.slot_us;
  s.count_from_us = from;
  s.start_us = from + static_cast<uint64_t>(s.backoff_slots) * timing_.slot_us;
}

void AirMedium::on_event(Station& s, Event e, uint64_t t_us) {
  switch (e) {
    case Event::queued:
      if (s.mac == Mac::empty) s.mac = Mac::arriving;
      return;
    case Event::ready:
      if (s.mac != Mac::arriving) return;
      s.mac = Mac::contending;
      if (!busy_ && t_us >= idle_from_us_ + timing_.difs_us) {
        // Idle for DIFS already: the frame goes at once.
        s.backoff_slots = 0;
        s.count_from_us = s.start_us = t_us;
        return;
      }
      ++s.stats.deferrals;
      s.backoff_slots = static_cast<uint32_t>(s.rng.below(timing_.cw_min + 1u));
      if (!busy_) plan(s);
      return;
    case Event::medium_busy:
      // Frozen: the slots counted before the medium went busy are used up.
      if (s.mac != Mac::contending || s.count_from_us > t_us) return;
      s.backoff_slots -= std::min<uint64_t>(s.backoff_slots, (t_us - s.count_from_us) / timing_.slot_us);
      return;
    case Event::medium_idle:
      if (s.mac == Mac::contending) plan(s);
      return;
    case Event::start: {
      s.mac = Mac::transmitting;
      s.start_us = t_us;
      const uint64_t wait = t_us - s.front().ready_us;
      s.stats.queue_total_us += wait;
      s.stats.queue_max_us = static_cast<uint32_t>(std::max<uint64_t>(s.stats.queue_max_us, wait));
      s.stats.tx_us += s.front().air_us;
      ++s.stats.started;
      return;
    }
    case Event::end:
      s.head = (s.head + 1) % s.ring.size();
      --s.count;
      if (s.count == 0) {
        s.mac = Mac::empty;
      } else if (s.front().ready_us <= t_us) {
        // Back-to-back frames: a new backoff after every transmission.
        ++s.stats.deferrals;
        s.mac = Mac::contending;
        s.backoff_slots = static_cast<uint32_t>(s.rng.below(timing_.cw_min + 1u));
      } else {
        s.mac = Mac::arriving;
      }
      return;
  }
}

uint64_t AirMedium::key_of(const Station& s, Mac mac) {
  if (s.mac != mac) return UINT64_MAX;
  return mac == Mac::arriving ? s.front().ready_us : s.start_us;
}

AirMedium::Station* AirMedium::earliest(Mac mac) {
  Station* best = nullptr;
  uint64_t t = UINT64_MAX;
  for (Station& s : stations_) {
    const uint64_t k = key_of(s, mac);
    if (k < t) {
      t = k;
      best = &s;
    }
  }
  return best;
}

uint64_t AirMedium::earliest_time(Mac mac) const {
  uint64_t t = UINT64_MAX;
  for (const Station& s : stations_) t = std::min(t, key_of(s, mac));
  return t;
}

void AirMedium::begin_busy(uint64_t t_us) {
  // Everyone whose countdown ends within one slot of the first start cannot
  // sense it yet and starts too.
  const uint64_t blind_until = t_us + timing_.slot_us;
  size_t group = 0;
  uint64_t end = t_us;
  for (Station& s : stations_) {
    if (s.mac != Mac::contending || s.start_us >= blind_until) continue;
    on_event(s, Event::start, s.start_us);
    end = std::max(end, s.start_us + s.front().air_us);
    ++group;
  }
  if (group > 1) {
    for (Station& s : stations_) {
      if (s.mac == Mac::transmitting) ++s.stats.collisions;
    }
  }
  for (Station& s : stations_) on_event(s, Event::medium_busy, t_us);
  busy_ = true;
  busy_us_ += end - t_us;
  busy_until_us_ = end;
}

void AirMedium::end_busy(AirSink& sink) {
  size_t group = 0;
  for (const Station& s : stations_) group += s.mac == Mac::transmitting ? 1 : 0;
  for (uint32_t i = 0; i < stations_.size(); ++i) {
    Station& s = stations_[i];
    if (s.mac != Mac::transmitting) continue;
    const Entry e = s.front();
    on_event(s, Event::end, busy_until_us_);
    sink.on_air_end(i, e.frame, s.start_us + e.air_us, group > 1);
  }
  busy_ = false;
  idle_from_us_ = busy_until_us_;
  for (Station& s : stations_) on_event(s, Event::medium_idle, idle_from_us_);
}

void AirMedium::advance(uint64_t t_us, AirSink& sink) {
  // Frames handed over at t_us or later are ready at t_us or later, so only
  // what happens before t_us is settled: a ready moment before t_us, a busy
  // period ending by t_us, and a start whose blind slot has passed by t_us
  // (nobody still unknown can start within it and collide).
  if (t_us < settle_at_us_) return;
  for (;;) {
    Station* arriving = earliest(Mac::arriving);
    const uint64_t ready = arriving != nullptr ? arriving->front().ready_us : UINT64_MAX;
    if (busy_) {
      if (ready < busy_until_us_ && ready < t_us) {
        on_event(*arriving, Event::ready, ready);
        continue;
      }
      if (busy_until_us_ > t_us) break;
      end_busy(sink);
      continue;
    }
    const uint64_t start = earliest_time(Mac::contending);
    const uint64_t blind_end = start == UINT64_MAX ? UINT64_MAX : start + timing_.slot_us;
    // A frame ready within the blind slot of a start cannot sense it: it is
    // taken first, so that it joins (and collides with) that start.
    if (ready < blind_end && ready < t_us) {
      on_event(*arriving, Event::ready, ready);
      continue;
    }
    if (blind_end > t_us) break;
    begin_busy(start);
  }
  settle_at_us_ = next_event_us();
}

uint64_t AirMedium::next_event_us() const {
  // May be early, never late: the first time advance() could settle something.
  const uint64_t ready = earliest_time(Mac::arriving);
  const uint64_t next_ready = ready == UINT64_MAX ? ready : ready + 1;
  if (busy_) return std::min(next_ready, busy_until_us_);
  const uint64_t start = earliest_time(Mac::contending);
  return std::min(next_ready, start == UINT64_MAX ? start : start + timing_.slot_us);
}

void AirMedium::flush(uint32_t src, AirSink& sink) {
  Station& s = stations_[src];
  // A frame already on air finishes; everything behind it is gone.
  const size_t keep = s.mac == Mac::transmitting ? 1 : 0;
  while (s.count > keep) {
    const size_t last = (s.head + s.count - 1) % s.ring.size();
    sink.on_air_dropped(s.ring[last].frame);
    --s.count;
  }
  if (s.count == 0) s.mac = Mac::empty;
  settle_at_us_ = 0;  // look again at the next advance
}

uint32_t AirMedium::busy_ppm(uint64_t now_us) const {
  if (now_us <= start_us_) return 0;
  // Busy time may run a little past now (a frame on air): the fraction is capped at 1.
  const uint64_t busy = std::min<uint64_t>(busy_us_, now_us - start_us_);
  return static_cast<uint32_t>(busy * 1000000u / (now_us - start_us_));
}

}  // namespace sg::sim
