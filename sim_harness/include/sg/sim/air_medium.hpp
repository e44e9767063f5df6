// The shared 2.4 GHz channel of the airtime model: every endpoint hears every
// other (one room, no hidden stations), one frame at a time.
//
// Each endpoint has a transmit queue. A frame whose turn comes while the
// medium has been idle for DIFS goes at once; otherwise the sender defers
// (carrier sense) and counts down a random backoff of 0..CW slots, only
// while the medium is idle, frozen while it is busy (802.11 DCF). After each
// of its transmissions a sender backs off again before its next frame.
// Transmissions that start less than one slot apart cannot hear each other:
// they overlap at every receiver and are all lost (no capture). ESP-NOW
// broadcast has no ACK, hence no retry and no contention-window growth; the
// firmware sends only broadcasts, so unicast retries are not modelled.
//
// The medium advances in integer microseconds through its own events (ends
// of transmissions, ready frames, ends of countdowns), never in slot steps.
// A frame handed over by the firmware during a physics step enters the
// queue at a moment drawn uniformly within that step: the firmware's sends
// are spread over the step on hardware, and without this every module
// polled in the same step would find the medium idle at the same
// microsecond and collide. All draws come from each endpoint's own stream.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sg/sim/airtime.hpp"
#include "sg/sim/rng.hpp"

namespace sg::sim {

struct AirParams {
  bool enabled = false;                          ///< off: the channel is today's latency/loss model alone
  proto::PhyRate phy = proto::PhyRate::dsss_1m;  ///< ESP-NOW's default rate
  uint32_t send_spread_us = 0;                   ///< a send enters the queue within this after the call
  size_t queue_frames = 16;                      ///< transmit queue per endpoint; a full queue refuses the send
};

/// One endpoint's counters.
struct AirStats {
  uint64_t tx_us = 0;           ///< airtime of its frames
  uint64_t started = 0;         ///< transmissions started
  uint64_t collisions = 0;      ///< of those, lost in an overlap
  uint64_t deferrals = 0;       ///< frames that could not go at once (medium busy, not idle for DIFS, or behind another) and backed off
  uint64_t refused = 0;         ///< sends refused: the queue was full
  uint64_t queue_total_us = 0;  ///< sum over started frames of (start - ready), ready: the frame entered the queue
  uint32_t queue_max_us = 0;    ///< longest (start - ready)
};

/// Told when a frame leaves the air (or is dropped from a queue).
class AirSink {
 public:
  virtual ~AirSink() = default;
  /// The frame `frame` of endpoint `src` ended at `end_us`; `collided`: it overlapped another.
  virtual void on_air_end(uint32_t src, uint32_t frame, uint64_t end_us, bool collided) = 0;
  /// A queued frame that will never be sent (its sender lost power).
  virtual void on_air_dropped(uint32_t frame) = 0;
};

class AirMedium {
 public:
  AirMedium(size_t endpoints, const AirParams& params, uint64_t seed, uint64_t start_us);

  /// Queues frame `frame` (`len` bytes) of endpoint `src` handed over at now_us.
  /// False when the queue is full (nothing changes).
  bool enqueue(uint32_t src, uint32_t frame, size_t len, uint64_t now_us);
  /// Runs every event at or before t_us.
  void advance(uint64_t t_us, AirSink& sink);
  /// The first time at which advance() may settle something (early, never
  /// late); UINT64_MAX if the medium is idle and every queue empty.
  uint64_t next_event_us() const;
  /// Drops the queued frames of `src` that are not on air yet.
  void flush(uint32_t src, AirSink& sink);

  const AirParams& params() const { return params_; }
  const PhyTiming& timing() const { return timing_; }
  const AirStats& stats(uint32_t endpoint) const { return stations_[endpoint].stats; }
  /// Microseconds the medium was busy (overlaps counted once) since start,
  /// up to the last event run.
  uint64_t busy_us() const { return busy_us_; }
  uint64_t start_us() const { return start_us_; }
  /// Busy fraction since start as of now_us, parts per million.
  uint32_t busy_ppm(uint64_t now_us) const;

 private:
  /// One sender's MAC: nothing queued, a frame on its way into the MAC
  /// (ready later), counting down a backoff, or on air.
  enum class Mac : uint8_t { empty, arriving, contending, transmitting };
  enum class Event : uint8_t { queued, ready, medium_busy, medium_idle, start, end };
  struct Entry {
    uint32_t frame = 0;
    uint32_t air_us = 0;
    uint64_t ready_us = 0;
  };
  struct Station {
    Rng rng;
    std::vector<Entry> ring;
    size_t head = 0;
    size_t count = 0;
    Mac mac = Mac::empty;
    uint32_t backoff_slots = 0;  // contending: slots still to count
    uint64_t count_from_us = 0;  // contending, medium idle: slot boundary the countdown runs from
    uint64_t start_us = 0;       // contending: planned start; transmitting: actual start
    AirStats stats;
    const Entry& front() const { return ring[head]; }
  };

  /// The one transition function of a station's MAC.
  void on_event(Station& s, Event e, uint64_t t_us);
  void plan(Station& s);
  void begin_busy(uint64_t t_us);
  void end_busy(AirSink& sink);
  Station* earliest(Mac mac);
  uint64_t earliest_time(Mac mac) const;
  static uint64_t key_of(const Station& s, Mac mac);

  AirParams params_;
  PhyTiming timing_;
  uint64_t start_us_;
  std::vector<Station> stations_;
  bool busy_ = false;
  uint64_t busy_until_us_ = 0;
  uint64_t idle_from_us_ = 0;  // end of the last busy period
  uint64_t busy_us_ = 0;
  // advance() has nothing to do before this (it runs on every physics step).
  uint64_t settle_at_us_ = 0;
};

}  // namespace sg::sim
