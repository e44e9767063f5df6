// The device end of the serial link, shared by the coordinator and a
// module's provisioning port: frames in (decode, count, the handshake lock),
// replies, nacks and events out.
//
// Handshake rules kept here so that both devices follow them alike:
//  - a hello of another schema (fingerprint or protocol version) is still
//    answered with info, whose layout every version can read, and locks the
//    endpoint: every other request is refused with fingerprint_mismatch until
//    a matching hello arrives;
//  - a frame of another protocol version is answered too (its CRC held, so
//    its seq is trusted): a hello with info, anything else with a bad_version
//    nack. A host of any version thus learns what it talks to instead of
//    waiting for a timeout.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/bytes.hpp"
#include "sg/config.hpp"
#include "sg/hal.hpp"
#include "sg/proto/messages.hpp"
#include "sg/proto/status.hpp"
#include "sg/request_result.hpp"
#include "sg/serial_frame.hpp"
#include "sg/stat_counters.hpp"

namespace sg {

/// What a device is, for its info reply.
struct DeviceFacts {
  const char* firmware_version;  ///< static text, at most 24 bytes used
  proto::Role role;
  uint8_t modules;       ///< modules in the active table (0 if none)
  uint16_t max_nodes;
  uint16_t max_edges;
  uint32_t tick_period_us;
  uint32_t device_id;
};

/// The info reply: this build's protocol version, fingerprint and limits,
/// and the device's own facts.
proto::Info device_info(const DeviceFacts& d);

class SerialEndpoint {
 public:
  /// Reads at most max_reads chunks from link and serves every frame that
  /// completes. Server provides
  ///   RequestResult on_request(uint8_t msg_id, uint16_t seq, const uint8_t* payload, size_t len);
  ///   RequestResult on_hello(const proto::Hello& h, uint16_t seq);   // replies info
  /// and answers every request exactly once (the endpoint nacks refusals).
  template <class Server>
  void serve(SerialLink& link, size_t max_reads, StatCounters& stats, Server& server) {
    uint8_t in[64];
    for (size_t reads = 0; reads < max_reads; ++reads) {
      const size_t n = link.read(in, sizeof in);
      if (n == 0) break;
      for (size_t i = 0; i < n; ++i) {
        SerialDecoder::Frame f{};
        const Status s = decoder_.push(in[i], &f);
        if (s == Status::not_found) continue;
        if (s == Status::ok) {
          stats.count(proto::Stat::serial_frames_rx);
          answer(link, stats, f.seq, serve_frame(f, server));
        } else {
          stats.count(proto::Stat::serial_errors);
          if (s == Status::bad_version) answer(link, stats, f.seq, serve_foreign(f, server));
        }
      }
    }
  }

  /// Sends m with this seq; serial_frames_tx counts frames written.
  template <class M>
  Status send(SerialLink& link, const M& m, uint16_t seq, StatCounters& stats) {
    size_t len = 0;
    const Status s = serial_encode_msg(m, seq, frame_ + 1, sizeof frame_ - 1, &len);
    if (s != Status::ok) return s;
    return write(link, len, stats);
  }
  /// Sends an event with the next event seq (the host counts lost events by it).
  template <class M>
  Status send_event(SerialLink& link, const M& m, StatCounters& stats) {
    size_t len = 0;
    const Status s = serial_encode_msg(m, event_seq_, frame_ + 1, sizeof frame_ - 1, &len);
    if (s != Status::ok) return s;
    ++event_seq_;
    return write(link, len, stats);
  }
  Status send_nack(SerialLink& link, uint16_t seq, const RequestResult& r, StatCounters& stats);

  /// A hello of another schema was the last one seen.
  bool locked() const { return locked_; }

 private:
  template <class Server>
  RequestResult serve_frame(const SerialDecoder::Frame& f, Server& server) {
    if (f.msg_id == proto::Hello::kId) {
      proto::Hello h;
      if (proto::decode(f.payload, f.len, &h) == Status::ok) {
        locked_ = h.fingerprint != proto::kFingerprint || h.protocol_version != proto::kProtocolVersion;
      }
    } else if (locked_) {
      return RequestResult::refused(Status::fingerprint_mismatch, kNoDetail,
                                    "schema fingerprint mismatch: send a matching hello");
    }
    RequestResult r = server.on_request(f.msg_id, f.seq, f.payload, f.len);
    if (!r.ok() && r.reason[0] == '\0') r.reason = dispatch_reason(r.status);
    return r;
  }
  template <class Server>
  RequestResult serve_foreign(const SerialDecoder::Frame& f, Server& server) {
    if (f.msg_id != proto::Hello::kId) {
      return RequestResult::refused(Status::bad_version, kNoDetail, "protocol version differs: send hello");
    }
    // Only the version byte of another protocol's hello is trusted; the
    // fingerprint is read where this protocol's hello keeps it.
    proto::Hello h;
    h.protocol_version = f.version;
    h.fingerprint = f.len >= 5 ? load_u32(f.payload + 1) : 0;
    locked_ = true;
    return server.on_hello(h, f.seq);
  }
  static const char* dispatch_reason(Status s);
  void answer(SerialLink& link, StatCounters& stats, uint16_t seq, const RequestResult& r) {
    if (!r.ok()) (void)send_nack(link, seq, r, stats);
  }
  Status write(SerialLink& link, size_t len, StatCounters& stats);

  SerialDecoder decoder_;
  uint8_t frame_[kMaxSerialFrame + 1] = {};  // [0] is the flush delimiter written before every frame
  uint16_t event_seq_ = 0;
  bool locked_ = false;
};

}  // namespace sg
