// Every serial request of the schema. A handler either sends its reply and
// returns done, or returns the refusal (status, detail, reason) that the
// SerialEndpoint sends as the nack. Refusals change nothing. Handlers reach
// the coordinator's state only through its methods and the parts it owns.
#include "sg/bytes.hpp"
#include "sg/coordinator.hpp"
#include "sg/fast_math.hpp"

namespace sg {

struct Coordinator::RequestServer {
  Coordinator& c;

  template <class M>
  RequestResult reply(const M& m, uint16_t seq) {
    (void)c.host_.send(c.serial_, m, seq, c.stats_);  // a failed write cannot be reported over the same link
    return RequestResult::done();
  }
  RequestResult ack(uint16_t seq) { return reply(proto::Ack{}, seq); }
  static RequestResult refuse(Status s, uint16_t detail, const char* reason) {
    return RequestResult::refused(s, detail, reason);
  }

  // ---- the two entry points of SerialEndpoint::serve
  RequestResult on_request(uint8_t msg_id, uint16_t seq, const uint8_t* payload, size_t len) {
    Dispatch d{*this, RequestResult::done()};
    const Status s = proto::dispatch_serial(msg_id, seq, payload, len, d);
    if (s == Status::ok) return RequestResult::done();
    // A handler's refusal carries its own reason; a decode failure only its status.
    return d.result.status == s ? d.result : RequestResult::refused(s);
  }
  RequestResult on_hello(const proto::Hello&, uint16_t seq) {
    const DeviceFacts d{c.cfg_.firmware_version, c.cfg_.role, c.module_count(), static_cast<uint16_t>(kMaxNodes),
                        static_cast<uint16_t>(kMaxEdges), c.tick_period_us(), c.cfg_.device_id};
    return reply(device_info(d), seq);
  }

  // The target of proto::dispatch_serial: one on() per request. Each returns
  // the Status dispatch_serial passes on, and keeps the full refusal.
  struct Dispatch {
    RequestServer& srv;
    RequestResult result;

    Status take(const RequestResult& r) {
      result = r;
      return r.status;
    }
    Coordinator& c() { return srv.c; }

    Status on(const proto::Hello& m, uint16_t seq) { return take(srv.on_hello(m, seq)); }

    // ---- graph tables
    Status on(const proto::TableBegin& m, uint16_t seq) { return done_or(c().tables_.begin(m.total_len, m.hash), seq); }
    Status on(const proto::TableChunk& m, uint16_t seq) {
      return done_or(c().tables_.chunk(m.offset, m.data.data, m.data.size), seq);
    }
    Status on(const proto::TableCommit& m, uint16_t seq) { return done_or(c().tables_.commit(m.hash, c().stats_), seq); }
    Status on(const proto::TableAbort&, uint16_t seq) {
      c().tables_.abort();
      return take(srv.ack(seq));
    }
    Status on(const proto::TableRead& m, uint16_t seq) {
      const TableBlob* b = c().tables_.active();
      if (b == nullptr) return take(refuse(Status::not_found, kNoDetail, "no active table"));
      if (m.max_len > proto::kMaxChunk) return take(refuse(Status::bad_field, kNoDetail, "max_len above MAX_CHUNK"));
      if (m.offset > b->len) return take(refuse(Status::table_bad_offset, kNoDetail, "offset past the table"));
      proto::TableData d;
      d.total_len = static_cast<uint32_t>(b->len);
      d.hash = b->info.hash;
      d.offset = m.offset;
      size_t n = b->len - m.offset;
      if (n > m.max_len) n = m.max_len;
      d.data.size = static_cast<uint16_t>(n);
      copy_bytes(d.data.data, b->bytes + m.offset, n);
      return take(srv.reply(d, seq));
    }
    Status on(const proto::SetBases& m, uint16_t seq) {
      return done_or(c().tables_.set_bases(m.first, m.bases.data, m.bases.size), seq);
    }
    Status on(const proto::SetTick& m, uint16_t seq) {
      if (m.period_us < proto::kTickMinUs || m.period_us > proto::kTickMaxUs) {
        return take(refuse(Status::bad_tick_period, kNoDetail, "tick outside TICK_MIN_US..TICK_MAX_US"));
      }
      c().set_tick_period(m.period_us);
      return take(srv.ack(seq));
    }

    // ---- run state
    Status on(const proto::RunControl& m, uint16_t seq) { return done_or(c().run_control(m.op), seq); }
    Status on(const proto::ModuleControl& m, uint16_t seq) { return done_or(c().module_control(m.module, m.op), seq); }
    Status on(const proto::RearmPolicy& m, uint16_t seq) {
      return done_or(c().set_rearm_policy(m.max_failsafe_ms), seq);
    }

    // ---- device
    Status on(const proto::Provision& m, uint16_t seq) {
      Identity id;
      id.device_id = m.device_id;
      id.network_id = m.network_id;
      copy_bytes(id.key, m.key, kKeyBytes);
      const RequestResult r = c().provision(id);
      wipe_identity(&id);
      return done_or(r, seq);
    }
    Status on(const proto::GetStats&, uint16_t seq) {
      proto::Stats st;
      c().stats_.fill(&st, c().radio_.driver_stats());
      const LawComparison& lc = c().law_.comparison();
      StatCounters::put(&st, proto::Stat::law_compare_ticks, lc.ticks);
      StatCounters::put(&st, proto::Stat::law_compare_differing, lc.ticks_differing);
      StatCounters::put(&st, proto::Stat::law_compare_max_diff, lc.max_difference);
      return take(srv.reply(st, seq));
    }
    Status on(const proto::CalibSet& m, uint16_t seq) { return done_or(c().calib_.set(m, c().store_), seq); }
    Status on(const proto::CalibGet& m, uint16_t seq) {
      if (m.node >= kMaxNodes) return take(refuse(Status::bad_field, m.node, "node outside MAX_NODES"));
      return take(srv.reply(c().calib_.get(m.node), seq));
    }

    // ---- learner
    Status on(const proto::LearnerConfig& m, uint16_t seq) {
      sg::LearnerConfig cfg;
      cfg.target_rad = m.target_rad;
      cfg.weight = m.weight;
      cfg.period_us = static_cast<uint32_t>(m.period_ms) * 1000u;
      cfg.epsilon_rad = m.epsilon_rad;
      cfg.ucb_c = m.ucb_c;
      cfg.lock_cycles = m.lock_cycles;
      if (c().learner_.configure(cfg) != Status::ok) {
        return take(refuse(Status::bad_field, kNoDetail, "learner constant not finite or out of range"));
      }
      c().on_learner_changed();
      return take(srv.ack(seq));
    }
    Status on(const proto::LearnerCandidates& m, uint16_t seq) {
      if (m.left.size != m.right.size || m.left.size != m.sign.size) {
        return take(refuse(Status::bad_field, kNoDetail, "left, right and sign differ in length"));
      }
      LearnerCandidate cand[kMaxCandidates];
      for (size_t i = 0; i < m.left.size; ++i) cand[i] = {m.left.data[i], m.right.data[i], m.sign.data[i]};
      uint16_t bad = kNoDetail;
      const Status s = c().learner_.add_candidates(m.clear == 1, cand, m.left.size, c().node_count(), &bad);
      if (s != Status::ok) {
        return take(refuse(s, bad, "candidate needs an even left node, odd right node in the table, sign +-1"));
      }
      c().on_learner_changed();
      return take(srv.ack(seq));
    }
    Status on(const proto::LearnerControl& m, uint16_t seq) {
      Learner& l = c().learner_;
      switch (m.op) {
        case proto::LearnerOp::start:
          if (l.start() != Status::ok) return take(refuse(Status::bad_state, kNoDetail, "no learner candidates"));
          break;
        case proto::LearnerOp::stop: l.stop(); break;
        case proto::LearnerOp::clear_links: l.clear_links(); break;
      }
      return take(srv.ack(seq));
    }
    Status on(const proto::LearnerStatus&, uint16_t seq) {
      const Learner& l = c().learner_;
      proto::LearnerState st;
      st.running = l.running() ? 1 : 0;
      st.locked = l.locked() ? 1 : 0;
      st.decisions = l.decisions();
      st.candidates = static_cast<uint8_t>(l.candidate_count());
      st.positive = l.positive_links();
      st.negative = l.negative_links();
      st.error_rad = abs_f(l.last_error_rad());
      return take(srv.reply(st, seq));
    }

    // ---- simulation only
    Status on(const proto::SimStep& m, uint16_t seq) {
      if (c().sim_ == nullptr) return take(refuse(Status::unsupported, kNoDetail, "simulation-only request"));
      const Status s = c().sim_->on_sim_step(m, seq);  // ok: the world acks after the ticks
      return take(s == Status::ok ? RequestResult::done() : refuse(s, kNoDetail, "sim_step refused"));
    }
    Status on(const proto::SimFault& m, uint16_t seq) {
      if (c().sim_ == nullptr) return take(refuse(Status::unsupported, kNoDetail, "simulation-only request"));
      const Status s = c().sim_->on_sim_fault(m, seq);
      return take(s == Status::ok ? srv.ack(seq) : refuse(s, m.target, "sim_fault refused"));
    }
    Status on(const proto::SimPlant& m, uint16_t seq) {
      if (c().sim_ == nullptr) return take(refuse(Status::unsupported, kNoDetail, "simulation-only request"));
      const Status s = c().sim_->on_sim_plant(m, seq);
      return take(s == Status::ok ? srv.ack(seq) : refuse(s, m.node, "sim_plant refused"));
    }
    Status on(const proto::SimRadio& m, uint16_t seq) {
      if (c().sim_ == nullptr) return take(refuse(Status::unsupported, kNoDetail, "simulation-only request"));
      const Status s = c().sim_->on_sim_radio(m, seq);
      return take(s == Status::ok ? srv.ack(seq) : refuse(s, kNoDetail, "sim_radio refused"));
    }

    /// Acks a request the coordinator took, or keeps its refusal.
    Status done_or(const RequestResult& r, uint16_t seq) { return take(r.ok() ? srv.ack(seq) : r); }
  };
};

void Coordinator::serve_host() {
  RequestServer srv{*this};
  host_.serve(serial_, 64, stats_, srv);
}

RequestResult Coordinator::module_control(uint8_t module, proto::ModuleOp op) {
  if (module >= table_.modules()) return RequestResult::refused(Status::bad_module, module, "module not in the active table");
  if (coordinator_run_outputs(run_).gateway) {
    return RequestResult::refused(Status::bad_state, kNoDetail, "deactivation runs in centralized mode only");
  }
  ModuleTrack& t = track_[module];
  if (op == proto::ModuleOp::deactivate) {
    t.deactivated = true;
    t.reactivating = false;
    start_burst(proto::RadioOp::deactivate, module, table_.base(2u * module), table_.base(2u * module + 1));
  } else {
    t.deactivated = false;
    t.reactivating = true;
    start_burst(proto::RadioOp::reactivate, module, 0, 0);
  }
  return RequestResult::done();
}

RequestResult Coordinator::set_rearm_policy(uint32_t max_failsafe_ms) {
  if (max_failsafe_ms > proto::kRearmMaxFailsafeMs) {
    return RequestResult::refused(Status::bad_field, kNoDetail, "max_failsafe_ms above REARM_MAX_FAILSAFE_MS");
  }
  rearm_max_failsafe_ms_ = max_failsafe_ms;
  return RequestResult::done();
}

RequestResult Coordinator::provision(const Identity& id) {
  bool network_changed = false;
  if (session_.provision(id, &network_changed) != Status::ok) {
    return RequestResult::refused(Status::store_error, kNoDetail, "could not store the identity");
  }
  // A new network forgets every module: their reports under the old key are gone.
  if (network_changed) {
    for (ModuleTrack& t : track_) t = ModuleTrack{};
  }
  return RequestResult::done();
}

Status Coordinator::send_ack(uint16_t seq) { return host_.send(serial_, proto::Ack{}, seq, stats_); }

Status Coordinator::send_nack(uint16_t seq, Status status, uint16_t detail, const char* reason) {
  return host_.send_nack(serial_, seq, RequestResult::refused(status, detail, reason != nullptr ? reason : ""), stats_);
}

void Coordinator::send_log(proto::LogLevel level, const char* text) {
  // Log lines are static texts chosen in the core: they never carry key bytes.
  proto::Log lg;
  lg.level = level;
  set_text(&lg.text, text);
  (void)host_.send_event(serial_, lg, stats_);
}

void Coordinator::send_telemetry() {
  proto::Telemetry& t = telemetry_;
  const size_t nodes = table_.nodes();
  t.tick = ticks_.index;
  t.time_us = clock_.now_us();
  t.table_hash = table_.hash();
  t.state = state_flags();
  t.angle.size = t.cmp.size = t.node_flags.size = static_cast<uint16_t>(nodes);
  for (size_t i = 0; i < nodes; ++i) {
    t.angle.data[i] = nodes_.angle[i];
    t.cmp.data[i] = nodes_.cmp[i];
    t.node_flags.data[i] = nodes_.flags[i];
  }
  t.r_left = order_.r_left_counts;
  t.r_right = order_.r_right_counts;
  t.psi_left = order_.psi_left_counts;
  t.psi_right = order_.psi_right_counts;
  if (host_.send_event(serial_, t, stats_) == Status::ok) stats_.count(proto::Stat::telemetry_tx);
}

void Coordinator::send_learner_event(const proto::LearnerEvent& ev) { (void)host_.send_event(serial_, ev, stats_); }

}  // namespace sg
