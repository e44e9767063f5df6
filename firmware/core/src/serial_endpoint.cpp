// SerialEndpoint: the parts that are not templates (nack, write, reasons).
#include "sg/serial_endpoint.hpp"

namespace sg {

proto::Info device_info(const DeviceFacts& d) {
  proto::Info info;
  info.protocol_version = proto::kProtocolVersion;
  info.fingerprint = proto::kFingerprint;
  set_text(&info.firmware_version, d.firmware_version);
  info.role = d.role;
  info.modules = d.modules;
  info.max_nodes = d.max_nodes;
  info.max_edges = d.max_edges;
  info.top = kTop;
  info.tick_min_us = proto::kTickMinUs;
  info.tick_max_us = proto::kTickMaxUs;
  info.tick_period_us = d.tick_period_us;
  info.max_body = static_cast<uint16_t>(proto::kMaxBody);
  info.device_id = d.device_id;
  return info;
}

Status SerialEndpoint::send_nack(SerialLink& link, uint16_t seq, const RequestResult& r, StatCounters& stats) {
  proto::Nack n;
  n.status = r.status;
  n.detail = r.detail;
  set_text(&n.reason, r.reason != nullptr && r.reason[0] != '\0' ? r.reason : status_name(r.status));
  return send(link, n, seq, stats);
}

const char* SerialEndpoint::dispatch_reason(Status s) {
  switch (s) {
    case Status::unknown_message: return "no such request";
    case Status::bad_length: return "payload length wrong for this message";
    case Status::bad_field: return "field value not allowed";
    default: return "";
  }
}

Status SerialEndpoint::write(SerialLink& link, size_t len, StatCounters& stats) {
  // Every frame goes out as 0x00 | COBS(body) | 0x00: the leading delimiter
  // is an idle byte to any decoder, so a delimiter lost on the wire costs
  // only the frame it ended, not the next one as well.
  frame_[0] = 0x00;
  const Status w = link.write(frame_, len + 1);
  if (w == Status::ok) stats.count(proto::Stat::serial_frames_tx);
  return w;
}

}  // namespace sg
