// Module provisioning over serial: hello, provision and get_stats; every
// other request is refused as unsupported (a module is not a coordinator).
// Framing, the handshake lock and nacks are the SerialEndpoint's.
#include "sg/bytes.hpp"
#include "sg/module.hpp"

namespace sg {

struct Module::SerialServer {
  Module& m;
  SerialLink& link;

  template <class R>
  RequestResult reply(const R& r, uint16_t seq) {
    (void)m.serial_.send(link, r, seq, m.stats_);  // a failed write cannot be answered anyway
    return RequestResult::done();
  }

  RequestResult on_hello(const proto::Hello&, uint16_t seq) {
    // A module holds two nodes and no edges: it runs no law of its own.
    const DeviceFacts d{m.cfg_.firmware_version, m.cfg_.role, 0, 2, 0, m.period_us_, m.session_.device_id()};
    return reply(device_info(d), seq);
  }

  RequestResult on_request(uint8_t msg_id, uint16_t seq, const uint8_t* payload, size_t len) {
    Dispatch d{*this};
    const Status s = proto::dispatch_serial(msg_id, seq, payload, len, d);
    if (s == Status::ok) return RequestResult::done();
    return RequestResult::refused(s, kNoDetail, s == Status::unsupported ? "not supported by a module" : "");
  }

  // The target of proto::dispatch_serial: one on() per request a module answers.
  struct Dispatch {
    SerialServer& srv;

    Status on(const proto::Hello& h, uint16_t seq) { return srv.on_hello(h, seq).status; }
    Status on(const proto::Provision& p, uint16_t seq) {
      Identity id;
      id.device_id = p.device_id;
      id.network_id = p.network_id;
      copy_bytes(id.key, p.key, kKeyBytes);
      bool changed = false;
      const Status s = srv.m.session_.provision(id, &changed);
      wipe_identity(&id);
      if (s != Status::ok) return s;
      return srv.reply(proto::Ack{}, seq).status;
    }
    Status on(const proto::GetStats&, uint16_t seq) {
      proto::Stats st;
      srv.m.stats_.fill(&st, srv.m.radio_.driver_stats());
      return srv.reply(st, seq).status;
    }
    template <class M>
    Status on(const M&, uint16_t) {
      return Status::unsupported;
    }
  };
};

void Module::on_serial(SerialLink& link) {
  if (!boot_note_sent_ && boot_note_[0] != '\0') {
    // The module has no link at begin(): the boot problem goes out with the first service.
    boot_note_sent_ = true;
    proto::Log lg;
    lg.level = proto::LogLevel::error;
    set_text(&lg.text, boot_note_);
    (void)serial_.send(link, lg, 0, stats_);
  }
  SerialServer srv{*this, link};
  serial_.serve(link, SIZE_MAX, stats_, srv);
}

}  // namespace sg
