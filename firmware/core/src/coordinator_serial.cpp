// Every serial request of the schema. A handler either sends its reply and
// returns ok, or returns the refusal Status (with nack_detail_ and
// nack_reason_ set) and handle_frame() sends the nack. Refusals change nothing.
#include "sg/bytes.hpp"
#include "sg/coordinator.hpp"
#include "sg/fast_math.hpp"

namespace sg {

struct Coordinator::Handler {
  Coordinator& c;

  Status refuse(Status s, uint16_t detail, const char* reason) {
    c.nack_detail_ = detail;
    c.nack_reason_ = reason;
    return s;
  }
  Status ack(uint16_t seq) { return c.reply(proto::Ack{}, seq); }

  Status on(const proto::Hello& m, uint16_t seq) {
    c.fingerprint_locked_ = m.fingerprint != proto::kFingerprint || m.protocol_version != proto::kProtocolVersion;
    proto::Info info;
    info.protocol_version = proto::kProtocolVersion;
    info.fingerprint = proto::kFingerprint;
    set_text(&info.firmware_version, c.cfg_.firmware_version);
    info.role = c.cfg_.role;
    info.modules = c.table_.modules();
    info.max_nodes = static_cast<uint16_t>(kMaxNodes);
    info.max_edges = static_cast<uint16_t>(kMaxEdges);
    info.top = kTop;
    info.tick_min_us = proto::kTickMinUs;
    info.tick_max_us = proto::kTickMaxUs;
    info.tick_period_us = c.tick_period_us_;
    info.max_body = static_cast<uint16_t>(proto::kMaxBody);
    info.device_id = c.cfg_.device_id;
    return c.reply(info, seq);
  }

  // ---- graph tables
  Status on(const proto::TableBegin& m, uint16_t seq) {
    if (c.staging_ == Staging::pending) return refuse(Status::busy, kNoDetail, "a committed table waits for the next tick");
    if (m.total_len > kMaxTableBlob) return refuse(Status::table_capacity, kNoDetail, "table larger than this device holds");
    if (m.total_len < kTableHeaderBytes) return refuse(Status::table_bad_format, kNoDetail, "table shorter than its header");
    c.staging_ = Staging::receiving;
    c.expect_len_ = m.total_len;
    c.expect_hash_ = m.hash;
    c.staging_blob().len = 0;
    return ack(seq);
  }
  Status on(const proto::TableChunk& m, uint16_t seq) {
    if (c.staging_ != Staging::receiving) return refuse(Status::bad_state, kNoDetail, "chunk without table_begin");
    TableBlob& b = c.staging_blob();
    if (m.offset != b.len) return refuse(Status::table_bad_offset, kNoDetail, "chunk offset is not the next byte");
    if (m.offset + m.data.size > c.expect_len_) return refuse(Status::table_bad_offset, kNoDetail, "chunk past the announced length");
    copy_bytes(b.bytes + b.len, m.data.data, m.data.size);
    b.len += m.data.size;
    return ack(seq);
  }
  Status on(const proto::TableCommit& m, uint16_t seq) {
    const Status s = c.stage_commit(m.hash);
    if (s != Status::ok) return s;
    return ack(seq);
  }
  Status on(const proto::TableAbort&, uint16_t seq) {
    if (c.staging_ == Staging::receiving) c.staging_ = Staging::idle;
    return ack(seq);
  }
  Status on(const proto::TableRead& m, uint16_t seq) {
    const TableBlob* b = c.active_blob();
    if (b == nullptr) return refuse(Status::not_found, kNoDetail, "no active table");
    if (m.max_len > proto::kMaxChunk) return refuse(Status::bad_field, kNoDetail, "max_len above MAX_CHUNK");
    if (m.offset > b->len) return refuse(Status::table_bad_offset, kNoDetail, "offset past the table");
    proto::TableData d;
    d.total_len = static_cast<uint32_t>(b->len);
    d.hash = b->info.hash;
    d.offset = m.offset;
    size_t n = b->len - m.offset;
    if (n > m.max_len) n = m.max_len;
    d.data.size = static_cast<uint16_t>(n);
    copy_bytes(d.data.data, b->bytes + m.offset, n);
    return c.reply(d, seq);
  }
  Status on(const proto::SetBases& m, uint16_t seq) {
    if (c.staging_ == Staging::receiving) return refuse(Status::busy, kNoDetail, "a table transfer is in progress");
    const bool pending = c.staging_ == Staging::pending;
    TableBlob& dst = c.staging_blob();
    const TableBlob* src = pending ? &dst : c.active_blob();
    if (src == nullptr) return refuse(Status::not_found, kNoDetail, "no table to change");
    const size_t nodes = 2u * src->info.modules;
    if (m.first + m.bases.size > nodes) {
      return refuse(Status::bad_field, static_cast<uint16_t>(nodes > m.first ? nodes : m.first), "node outside the table");
    }
    for (size_t k = 0; k < m.bases.size; ++k) {
      if (m.bases.data[k] > kTop) {
        return refuse(Status::table_bad_comparator, static_cast<uint16_t>(m.first + k), "base comparator above TOP");
      }
    }
    if (!pending) {
      copy_bytes(dst.bytes, src->bytes, src->len);
      dst.len = src->len;
    }
    for (size_t k = 0; k < m.bases.size; ++k) {
      store_u16(dst.bytes + kTableHeaderBytes + 2u * (m.first + k), m.bases.data[k]);
    }
    TableError err;
    if (validate_table(dst.bytes, dst.len, &c.seen_, &dst.info, &err) != Status::ok) {
      c.staging_ = Staging::idle;  // cannot happen for a table that was valid; never apply it
      return refuse(err.status, err.detail, err.reason);
    }
    c.staging_ = Staging::pending;
    return ack(seq);
  }
  Status on(const proto::SetTick& m, uint16_t seq) {
    if (m.period_us < proto::kTickMinUs || m.period_us > proto::kTickMaxUs) {
      return refuse(Status::bad_tick_period, kNoDetail, "tick outside TICK_MIN_US..TICK_MAX_US");
    }
    c.tick_period_us_ = m.period_us;
    return ack(seq);
  }

  // ---- run state
  Status on(const proto::RunControl& m, uint16_t seq) {
    switch (m.op) {
      case proto::RunOp::start:
        if (!c.provisioned_) return refuse(Status::not_provisioned, kNoDetail, "no network key: provision first");
        if (!c.epoch_ok_) return refuse(Status::store_error, kNoDetail, "radio epoch not trusted: radio off (see log)");
        if (!c.floors_ok_) return refuse(Status::store_error, kNoDetail, "replay floors corrupt: radio off (see log)");
        if (c.estop_) return refuse(Status::estop_latched, kNoDetail, "emergency stop latched: arm first");
        c.running_ = true;
        break;
      case proto::RunOp::stop: c.running_ = false; break;
      case proto::RunOp::estop: c.enter_estop(); break;
      case proto::RunOp::arm:
        if (c.estop_) (void)save_u32(c.store_, StoreKey::estop, 0);
        c.estop_ = false;
        c.start_burst(proto::RadioOp::arm, kBroadcastId, 0, 0);
        break;
    }
    return ack(seq);
  }
  Status on(const proto::ModuleControl& m, uint16_t seq) {
    if (m.module >= c.table_.modules()) return refuse(Status::bad_module, m.module, "module not in the active table");
    ModuleTrack& t = c.track_[m.module];
    if (m.op == proto::ModuleOp::deactivate) {
      t.deactivated = true;
      t.reactivating = false;
      c.start_burst(proto::RadioOp::deactivate, m.module, c.table_.base(2u * m.module), c.table_.base(2u * m.module + 1));
    } else {
      t.deactivated = false;
      t.reactivating = true;
      c.start_burst(proto::RadioOp::reactivate, m.module, 0, 0);
    }
    return ack(seq);
  }

  // ---- device
  Status on(const proto::Provision& m, uint16_t seq) {
    Identity id;
    id.device_id = m.device_id;
    id.network_id = m.network_id;
    copy_bytes(id.key, m.key, kKeyBytes);
    // Replay windows and floors belong to a (network, key): kept when the
    // same identity is provisioned again (clearing them would let recordings
    // of the running session be replayed), cleared for a new network. The
    // identity is saved first: a power cut before the floors are cleared
    // leaves the new key with stale floors, which is safe (at worst deaf
    // until the modules' epochs pass them), never the reverse.
    const bool same = c.provisioned_ && c.same_network(id);
    Status s = save_identity(c.store_, id);
    // A new identity makes every recording under the old one useless, so the
    // floors and a corrupt epoch count can start again; under the same key a
    // corrupt record stays refused (old recordings would verify).
    if (s == Status::ok && !same) s = c.clear_module_epochs();
    if (s == Status::ok && !same && !c.epoch_ok_) s = save_u32(c.store_, StoreKey::boot_epoch, 0);
    if (s == Status::ok) {
      c.identity_ = id;
      c.provisioned_ = true;
    }
    wipe_identity(&id);
    if (s != Status::ok) return refuse(s, kNoDetail, "could not store the identity");
    return ack(seq);
  }
  Status on(const proto::GetStats&, uint16_t seq) {
    proto::Stats st;
    st.counters.size = static_cast<uint16_t>(kStatCount);
    for (size_t i = 0; i < kStatCount; ++i) st.counters.data[i] = c.stats_[i];
    return c.reply(st, seq);
  }
  Status on(const proto::CalibSet& m, uint16_t seq) {
    if (m.node >= kMaxNodes) return refuse(Status::bad_field, m.node, "node outside MAX_NODES");
    if (!is_finite(m.c0) || !is_finite(m.c1) || !is_finite(m.c2)) {
      return refuse(Status::bad_field, m.node, "calibration coefficient not finite");
    }
    if (m.cmp_min > m.cmp_max || m.cmp_max > kTop) return refuse(Status::bad_field, m.node, "bad comparator range");
    uint8_t* e = c.calib_ + 1 + m.node * kCalibEntryBytes;
    uint8_t old[kCalibEntryBytes];
    copy_bytes(old, e, sizeof old);
    const float coef[3] = {m.c0, m.c1, m.c2};
    e[0] = 1;
    copy_bytes(e + 1, coef, sizeof coef);
    store_u16(e + 13, m.cmp_min);
    store_u16(e + 15, m.cmp_max);
    if (c.store_.save(StoreKey::calibration, c.calib_, sizeof c.calib_) != Status::ok) {
      copy_bytes(e, old, sizeof old);
      return refuse(Status::store_error, m.node, "could not store the calibration");
    }
    return ack(seq);
  }
  Status on(const proto::CalibGet& m, uint16_t seq) {
    if (m.node >= kMaxNodes) return refuse(Status::bad_field, m.node, "node outside MAX_NODES");
    const uint8_t* e = c.calib_ + 1 + m.node * kCalibEntryBytes;
    proto::CalibData d;
    d.node = m.node;
    d.valid = e[0];
    float coef[3];
    copy_bytes(coef, e + 1, sizeof coef);
    d.c0 = coef[0];
    d.c1 = coef[1];
    d.c2 = coef[2];
    d.cmp_min = load_u16(e + 13);
    d.cmp_max = load_u16(e + 15);
    return c.reply(d, seq);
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
    if (c.learner_.configure(cfg) != Status::ok) {
      return refuse(Status::bad_field, kNoDetail, "learner constant not finite or out of range");
    }
    return ack(seq);
  }
  Status on(const proto::LearnerCandidates& m, uint16_t seq) {
    if (m.left.size != m.right.size || m.left.size != m.sign.size) {
      return refuse(Status::bad_field, kNoDetail, "left, right and sign differ in length");
    }
    LearnerCandidate cand[kMaxCandidates];
    for (size_t i = 0; i < m.left.size; ++i) cand[i] = {m.left.data[i], m.right.data[i], m.sign.data[i]};
    uint16_t bad = kNoDetail;
    const Status s = c.learner_.add_candidates(m.clear == 1, cand, m.left.size, c.table_.nodes(), &bad);
    if (s != Status::ok) {
      return refuse(s, bad, "candidate needs an even left node, odd right node in the table, sign +-1");
    }
    return ack(seq);
  }
  Status on(const proto::LearnerControl& m, uint16_t seq) {
    switch (m.op) {
      case proto::LearnerOp::start:
        if (c.learner_.start() != Status::ok) return refuse(Status::bad_state, kNoDetail, "no learner candidates");
        break;
      case proto::LearnerOp::stop: c.learner_.stop(); break;
      case proto::LearnerOp::clear_links: c.learner_.clear_links(); break;
    }
    return ack(seq);
  }
  Status on(const proto::LearnerStatus&, uint16_t seq) {
    proto::LearnerState st;
    st.running = c.learner_.running() ? 1 : 0;
    st.locked = c.learner_.locked() ? 1 : 0;
    st.decisions = c.learner_.decisions();
    st.candidates = static_cast<uint8_t>(c.learner_.candidate_count());
    st.positive = c.learner_.positive_links();
    st.negative = c.learner_.negative_links();
    st.error_rad = abs_f(c.learner_.last_error_rad());
    return c.reply(st, seq);
  }

  // ---- simulation only
  Status on(const proto::SimStep& m, uint16_t seq) {
    if (c.sim_ == nullptr) return refuse(Status::unsupported, kNoDetail, "simulation-only request");
    const Status s = c.sim_->on_sim_step(m, seq);  // ok: the world acks after the ticks
    return s == Status::ok ? s : refuse(s, kNoDetail, "sim_step refused");
  }
  Status on(const proto::SimFault& m, uint16_t seq) {
    if (c.sim_ == nullptr) return refuse(Status::unsupported, kNoDetail, "simulation-only request");
    const Status s = c.sim_->on_sim_fault(m, seq);
    return s == Status::ok ? ack(seq) : refuse(s, m.target, "sim_fault refused");
  }
  Status on(const proto::SimPlant& m, uint16_t seq) {
    if (c.sim_ == nullptr) return refuse(Status::unsupported, kNoDetail, "simulation-only request");
    const Status s = c.sim_->on_sim_plant(m, seq);
    return s == Status::ok ? ack(seq) : refuse(s, m.node, "sim_plant refused");
  }
  Status on(const proto::SimRadio& m, uint16_t seq) {
    if (c.sim_ == nullptr) return refuse(Status::unsupported, kNoDetail, "simulation-only request");
    const Status s = c.sim_->on_sim_radio(m, seq);
    return s == Status::ok ? ack(seq) : refuse(s, kNoDetail, "sim_radio refused");
  }
};

template <class M>
Status Coordinator::reply(const M& m, uint16_t seq) {
  size_t len = 0;
  const Status s = serial_encode_msg(m, seq, frame_ + 1, sizeof frame_ - 1, &len);
  if (s != Status::ok) return s;
  if (write_frame(len) == Status::ok) count(proto::Stat::serial_frames_tx);
  return Status::ok;  // answered; a failed write cannot be reported over the same link
}

Status Coordinator::send_ack(uint16_t seq) {
  size_t len = 0;
  const Status s = serial_encode_msg(proto::Ack{}, seq, frame_ + 1, sizeof frame_ - 1, &len);
  if (s != Status::ok) return s;
  const Status w = write_frame(len);
  if (w == Status::ok) count(proto::Stat::serial_frames_tx);
  return w;
}

Status Coordinator::send_nack(uint16_t seq, Status status, uint16_t detail, const char* reason) {
  proto::Nack n;
  n.status = status;
  n.detail = detail;
  set_text(&n.reason, reason != nullptr && reason[0] != '\0' ? reason : status_name(status));
  size_t len = 0;
  const Status s = serial_encode_msg(n, seq, frame_ + 1, sizeof frame_ - 1, &len);
  if (s != Status::ok) return s;
  const Status w = write_frame(len);
  if (w == Status::ok) count(proto::Stat::serial_frames_tx);
  return w;
}

void Coordinator::handle_frame(uint8_t msg_id, uint16_t seq, const uint8_t* payload, size_t len) {
  nack_detail_ = kNoDetail;
  nack_reason_ = "";
  Status s = Status::ok;
  if (fingerprint_locked_ && msg_id != proto::Hello::kId) {
    s = Status::fingerprint_mismatch;
    nack_reason_ = "schema fingerprint mismatch: send a matching hello";
  } else {
    Handler h{*this};
    s = proto::dispatch_serial(msg_id, seq, payload, len, h);
    if (s == Status::unknown_message && nack_reason_[0] == '\0') nack_reason_ = "no such request";
    if (s == Status::bad_length && nack_reason_[0] == '\0') nack_reason_ = "payload length wrong for this message";
    if (s == Status::bad_field && nack_reason_[0] == '\0') nack_reason_ = "field value not allowed";
  }
  if (s != Status::ok) (void)send_nack(seq, s, nack_detail_, nack_reason_);
}

Status Coordinator::write_frame(size_t len) {
  // Every frame goes out as 0x00 | COBS(body) | 0x00: the leading delimiter
  // (an idle byte to any decoder) means a delimiter lost on the wire costs
  // only the frame it ended, not the next one too (issue 8, check 9).
  frame_[0] = 0x00;
  return serial_.write(frame_, len + 1);
}

bool Coordinator::same_network(const Identity& id) const {
  uint8_t diff = 0;
  for (size_t i = 0; i < kKeyBytes; ++i) diff |= static_cast<uint8_t>(id.key[i] ^ identity_.key[i]);
  return diff == 0 && id.network_id == identity_.network_id;
}

void Coordinator::send_log(proto::LogLevel level, const char* text) {
  // Log lines are static texts chosen in the core: they never carry key bytes.
  proto::Log lg;
  lg.level = level;
  set_text(&lg.text, text);
  size_t len = 0;
  if (serial_encode_msg(lg, event_seq_, frame_ + 1, sizeof frame_ - 1, &len) != Status::ok) return;
  ++event_seq_;
  if (write_frame(len) == Status::ok) count(proto::Stat::serial_frames_tx);
}

void Coordinator::send_telemetry() {
  proto::Telemetry& t = telemetry_;
  const size_t nodes = table_.nodes();
  t.tick = tick_index_;
  t.time_us = clock_.now_us();
  t.table_hash = table_.hash();
  t.state = state_flags();
  t.angle.size = t.cmp.size = t.node_flags.size = static_cast<uint16_t>(nodes);
  for (size_t i = 0; i < nodes; ++i) {
    t.angle.data[i] = angle_[i];
    t.cmp.data[i] = cmp_[i];
    t.node_flags.data[i] = node_flags_[i];
  }
  t.r_left = static_cast<uint16_t>(order_.r_left * static_cast<float>(proto::kRCounts) + 0.5f);
  t.r_right = static_cast<uint16_t>(order_.r_right * static_cast<float>(proto::kRCounts) + 0.5f);
  t.psi_left = rad_to_counts(order_.psi_left_rad);
  t.psi_right = rad_to_counts(order_.psi_right_rad);
  size_t len = 0;
  const Status s = serial_encode_msg(t, event_seq_, frame_ + 1, sizeof frame_ - 1, &len);
  if (s != Status::ok) return;
  ++event_seq_;
  if (write_frame(len) == Status::ok) {
    count(proto::Stat::serial_frames_tx);
    count(proto::Stat::telemetry_tx);
  }
}

void Coordinator::send_learner_event(const proto::LearnerEvent& ev) {
  size_t len = 0;
  if (serial_encode_msg(ev, event_seq_, frame_ + 1, sizeof frame_ - 1, &len) != Status::ok) return;
  ++event_seq_;
  if (write_frame(len) == Status::ok) count(proto::Stat::serial_frames_tx);
}

}  // namespace sg
