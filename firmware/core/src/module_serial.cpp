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
    const Status s = serial_encode_msg(r, seq, m.frame_ + 1, sizeof m.frame_ - 1, &len);
    if (s != Status::ok) return s;
    m.frame_[0] = 0x00;  // flush delimiter first, as the coordinator does (a lost delimiter costs one frame)
    const Status w = link.write(m.frame_, len + 1);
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
    // The same identity again keeps the replay window (else recordings of
    // the running session could be replayed); a new network starts from no
    // floor, or a coordinator with lower epochs would never be heard. The
    // identity is saved first: a cut before the floor is cleared leaves a
    // floor that is too high (deaf for a while), never one too low.
    uint8_t diff = 0;
    for (size_t i = 0; i < kKeyBytes; ++i) diff |= static_cast<uint8_t>(id.key[i] ^ m.identity_.key[i]);
    const bool same = m.provisioned_ && diff == 0 && id.network_id == m.identity_.network_id;
    Status s = save_identity(m.store_, id);
    if (s == Status::ok && !same && !m.epoch_ok_) s = save_u32(m.store_, StoreKey::boot_epoch, 0);  // see begin()
    if (s == Status::ok && !same) {
      s = save_u32(m.store_, StoreKey::peer_epoch, 0);
      if (s == Status::ok) {
        m.peer_epoch_ = 0;
        m.guard_ = ReplayGuard{};
        m.floor_ok_ = true;
      }
    }
    if (s == Status::ok) {
      m.identity_ = id;
      m.provisioned_ = m.epoch_ok_ && m.floor_ok_;  // a repaired epoch is used from the next boot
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
  const Status s = serial_encode(msg_id, seq, payload, len, frame_ + 1, sizeof frame_ - 1, &out);
  if (s != Status::ok) return s;
  frame_[0] = 0x00;
  const Status w = link.write(frame_, out + 1);
  if (w == Status::ok) count(proto::Stat::serial_frames_tx);
  return w;
}

void Module::on_serial(SerialLink& link) {
  if (!boot_note_sent_ && boot_note_[0] != '\0') {
    // The module has no link at begin(): the boot problem goes out with the first service.
    boot_note_sent_ = true;
    proto::Log lg;
    lg.level = proto::LogLevel::error;
    set_text(&lg.text, boot_note_);
    size_t len = 0;
    if (proto::encode(lg, body_, sizeof body_, &len) == Status::ok) {
      (void)serial_reply_raw(link, proto::Log::kId, 0, body_, len);
    }
  }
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
