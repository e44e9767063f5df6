// Module provisioning over serial: hello, provision and get_stats; every
// other request is refused as unsupported (a module is not a coordinator).
#include "sg/bytes.hpp"
#include "sg/module.hpp"

namespace sg {

struct Module::SerialHandler {
  Module& m;
  SerialLink& link;
  bool& locked;

  template <class R>
  Status reply(const R& r, uint16_t seq) {
    size_t len = 0;
    const Status s = serial_encode_msg(r, seq, m.frame_, sizeof m.frame_, &len);
    if (s != Status::ok) return s;
    const Status w = link.write(m.frame_, len);
    if (w == Status::ok) m.count(proto::Stat::serial_frames_tx);
    return Status::ok;  // the reply was produced; a failed write cannot be answered anyway
  }

  Status on(const proto::Hello& h, uint16_t seq) {
    locked = h.fingerprint != proto::kFingerprint || h.protocol_version != proto::kProtocolVersion;
    proto::Info info;
    info.protocol_version = proto::kProtocolVersion;
    info.fingerprint = proto::kFingerprint;
    set_text(&info.firmware_version, m.cfg_.firmware_version);
    info.role = m.cfg_.role;
    info.modules = 0;
    info.max_nodes = 2;
    info.max_edges = 0;
    info.top = kTop;
    info.tick_min_us = proto::kTickMinUs;
    info.tick_max_us = proto::kTickMaxUs;
    info.tick_period_us = m.period_us_;
    info.max_body = proto::kMaxBody;
    info.device_id = m.identity_.device_id;
    return reply(info, seq);
  }

  Status on(const proto::Provision& p, uint16_t seq) {
    Identity id;
    id.device_id = p.device_id;
    id.network_id = p.network_id;
    copy_bytes(id.key, p.key, kKeyBytes);
    const Status s = save_identity(m.store_, id);
    if (s == Status::ok) {
      m.identity_ = id;
      m.provisioned_ = true;
      m.guard_ = ReplayGuard{};  // a new network: no coordinator session known yet
      m.guard_.reset_floor(m.peer_epoch_ + 1);
    }
    wipe_identity(&id);
    if (s != Status::ok) return s;
    return reply(proto::Ack{}, seq);
  }

  Status on(const proto::GetStats&, uint16_t seq) {
    proto::Stats st;
    st.counters.size = static_cast<uint16_t>(kStatCount);
    for (size_t i = 0; i < kStatCount; ++i) st.counters.data[i] = m.stats_[i];
    return reply(st, seq);
  }

  template <class M>
  Status on(const M&, uint16_t) {
    return Status::unsupported;
  }
};

Status Module::serial_reply_raw(SerialLink& link, uint8_t msg_id, uint16_t seq, const uint8_t* payload, size_t len) {
  size_t out = 0;
  const Status s = serial_encode(msg_id, seq, payload, len, frame_, sizeof frame_, &out);
  if (s != Status::ok) return s;
  const Status w = link.write(frame_, out);
  if (w == Status::ok) count(proto::Stat::serial_frames_tx);
  return w;
}

void Module::on_serial(SerialLink& link) {
  uint8_t in[64];
  bool locked = serial_locked_;
  for (;;) {
    const size_t n = link.read(in, sizeof in);
    if (n == 0) break;
    for (size_t i = 0; i < n; ++i) {
      SerialDecoder::Frame f{};
      const Status s = decoder_.push(in[i], &f);
      if (s == Status::not_found) continue;
      if (s != Status::ok) {
        count(proto::Stat::serial_errors);
        continue;
      }
      count(proto::Stat::serial_frames_rx);
      Status r = Status::ok;
      if (locked && f.msg_id != proto::Hello::kId) {
        r = Status::fingerprint_mismatch;
      } else {
        SerialHandler h{*this, link, locked};
        r = proto::dispatch_serial(f.msg_id, f.seq, f.payload, f.len, h);
      }
      if (r != Status::ok) {
        proto::Nack nack;
        nack.status = r;
        nack.detail = kNoDetail;
        set_text(&nack.reason, r == Status::unsupported ? "not supported by a module" : status_name(r));
        size_t len = 0;
        if (proto::encode(nack, body_, sizeof body_, &len) == Status::ok) {
          (void)serial_reply_raw(link, proto::Nack::kId, f.seq, body_, len);
        }
      }
    }
  }
  serial_locked_ = locked;
}

}  // namespace sg
