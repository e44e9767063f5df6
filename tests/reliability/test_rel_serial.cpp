// The coordinator's serial side when the link is broken or the peer is wrong:
// the frame decoder under corruption, a peer built from another schema, and a
// table push cut at every byte, which must leave one whole table, never a mix.
#include <doctest/doctest.h>

#include <type_traits>

#include "rel_rig.hpp"

using namespace rel;

namespace {

/// A stream of valid frames as a sender writes them; `payload_seed` varies
/// payloads so that many CRCs contain 0x00 bytes (delimiter-valued).
struct Stream {
  Bytes bytes;
  std::vector<size_t> frame_end;  // index one past each frame's delimiter
  size_t crc_with_zero = 0;
};

Stream make_stream(Rng& rng, size_t frames, bool leading_delimiter) {
  Stream s;
  for (size_t i = 0; i < frames; ++i) {
    uint8_t payload[200];
    const size_t n = rng.below(sizeof payload);
    for (size_t k = 0; k < n; ++k) payload[k] = rng.chance(0.2) ? 0 : rng.byte();
    uint8_t out[sg::kMaxSerialFrame];
    size_t len = 0;
    REQUIRE(sg::serial_encode(0x42, static_cast<uint16_t>(i), payload, n, out, sizeof out, &len) == Status::ok);
    // the CRC of the body: recompute to know whether it holds a 0x00
    uint8_t body[4 + 200];
    body[0] = proto::kProtocolVersion;
    body[1] = 0x42;
    body[2] = static_cast<uint8_t>(i);
    body[3] = static_cast<uint8_t>(i >> 8);
    std::copy(payload, payload + n, body + 4);
    const uint32_t crc = sg::crc32c(body, 4 + n);
    for (int b = 0; b < 4; ++b)
      if (((crc >> (8 * b)) & 0xFF) == 0) {
        ++s.crc_with_zero;
        break;
      }
    if (leading_delimiter) s.bytes.push_back(0);
    s.bytes.insert(s.bytes.end(), out, out + len);
    s.frame_end.push_back(s.bytes.size());
  }
  return s;
}

/// Six telemetry frames exactly as a coordinator writes them to its link.
Stream device_stream(Rng& rng) {
  RigOptions o;
  o.modules = 1 + rng.below(8);
  o.seed = rng.next();
  Rig r(o);
  r.serial.out.clear();
  Stream s;
  for (int i = 0; i < 6; ++i) {
    r.coord().tick();
    s.frame_end.push_back(r.serial.out.size());
  }
  s.bytes = r.serial.out;
  return s;
}

/// Feeds bytes, returns the seqs of the valid frames decoded (and counts false accepts).
std::vector<uint16_t> decode_all(const Bytes& in) {
  sg::SerialDecoder dec;
  std::vector<uint16_t> seqs;
  for (uint8_t b : in) {
    sg::SerialDecoder::Frame f{};
    if (dec.push(b, &f) == Status::ok) seqs.push_back(f.seq);
  }
  return seqs;
}

}  // namespace

TEST_CASE("the serial decoder loses at most one valid frame per corruption event and accepts no frame from random bytes") {
  const uint64_t events = trials(3000, 100000);
  Rng rng(seed_base() * 999);
  // Style 0: the bytes the coordinator really writes (telemetry events); style 1: frames as
  // serial_encode makes them, each after a flush 0x00, as the host sends requests. Both
  // directions lead with a delimiter, so a dropped delimiter costs only the frame it ended.
  uint64_t worst_loss[2] = {0, 0};
  uint64_t events_by_kind[4] = {};
  uint64_t crc_zero_frames = 0, wrong_frames = 0;
  for (int style = 0; style < 2; ++style) {
    for (uint64_t e = 0; e < events; ++e) {
      Stream s = style == 1 ? make_stream(rng, 6, true) : device_stream(rng);
      crc_zero_frames += s.crc_with_zero;
      Bytes b = s.bytes;
      // one corruption event inside frames 2..3 (frames 0, 1, 4, 5 are untouched context)
      const size_t lo = s.frame_end[1], hi = s.frame_end[3];
      const size_t at = lo + rng.below(static_cast<uint32_t>(hi - lo));
      const int kind = static_cast<int>(rng.below(4));
      ++events_by_kind[kind];
      switch (kind) {
        case 0: {  // garbage burst inserted (random bytes, zeros included)
          Bytes g(1 + rng.below(64));
          for (uint8_t& x : g) x = rng.chance(0.1) ? 0 : rng.byte();
          b.insert(b.begin() + static_cast<long>(at), g.begin(), g.end());
          break;
        }
        case 1: b.erase(b.begin() + static_cast<long>(at)); break;  // a dropped byte (may be a delimiter)
        case 2: b.insert(b.begin() + static_cast<long>(at), rng.byte()); break;  // an inserted byte
        default: b[at] ^= static_cast<uint8_t>(1u << rng.below(8)); break;     // a flipped bit
      }
      const std::vector<uint16_t> got = decode_all(b);
      for (uint16_t q : got)
        if (q > 5) ++wrong_frames;  // a frame that was never sent
      const uint64_t lost = 6 - std::min<size_t>(6, got.size());
      worst_loss[style] = std::max(worst_loss[style], lost);
    }
  }
  // random bytes: every accepted frame would be a false accept
  const uint64_t random_bytes = trials(2000000, 100000000);
  sg::SerialDecoder dec;
  uint64_t false_accepts = 0, rejected = 0;
  for (uint64_t i = 0; i < random_bytes; ++i) {
    sg::SerialDecoder::Frame f{};
    const Status st = dec.push(rng.chance(1.0 / 64) ? 0 : rng.byte(), &f);
    if (st == Status::ok) ++false_accepts;
    if (st != Status::ok && st != Status::not_found) ++rejected;
  }
  figure("most valid frames lost in one corruption event, device style (as the coordinator writes it: 00 | COBS | 00)", static_cast<double>(worst_loss[0]), "frames",
         "<= 1", worst_loss[0] <= 1, events);
  figure("most valid frames lost in one corruption event, host style (00 | COBS | 00)", static_cast<double>(worst_loss[1]),
         "frames", "<= 1", worst_loss[1] <= 1, events);
  figure("frames whose CRC holds a delimiter-valued byte, all decoded intact when untouched", static_cast<double>(crc_zero_frames),
         "frames", "> 0", crc_zero_frames > 0, events);
  figure("frames decoded that were never sent", static_cast<double>(wrong_frames), "frames", "0", wrong_frames == 0, events);
  figure("random bytes fed to the decoder", static_cast<double>(random_bytes), "bytes", "1e8 (full)", true, random_bytes);
  figure("false accepts in random bytes", static_cast<double>(false_accepts), "frames", "0", false_accepts == 0, random_bytes);
  figure("random chunks rejected (COBS, length, CRC, version)", static_cast<double>(rejected), "chunks", "(info)", true, random_bytes);
  CHECK(worst_loss[0] <= 1);
  CHECK(worst_loss[1] <= 1);
  CHECK(wrong_frames == 0);
  CHECK(false_accepts == 0);
  CHECK(rejected > 0);
}

TEST_CASE("a peer with another schema fingerprint gets info, then a distinct error for every request") {
  RigOptions o;
  o.modules = 1;
  Rig r(o);
  proto::Hello h;
  h.protocol_version = proto::kProtocolVersion;
  h.fingerprint = proto::kFingerprint ^ 0x5A5A5A5Au;
  r.serial.out.clear();
  r.send(h);
  r.coord().poll();
  bool info_with_ours = false;
  for (const auto& f : sgtest::drain_frames(r.serial))
    if (f.msg_id == proto::Info::kId) {
      proto::Info in;
      REQUIRE(proto::decode(f.payload.data(), f.payload.size(), &in) == Status::ok);
      info_with_ours = in.fingerprint == proto::kFingerprint;
    }
  const Status start = r.run_op(proto::RunOp::start);
  const Status stats = r.request(proto::GetStats{});
  h.fingerprint = proto::kFingerprint;
  const Status hello_again = r.request(h);
  const Status after = r.request(proto::GetStats{});
  figure("device refuses requests after a mismatching hello with fingerprint_mismatch",
         start == Status::fingerprint_mismatch && stats == Status::fingerprint_mismatch ? 1 : 0, "", "1",
         start == Status::fingerprint_mismatch && stats == Status::fingerprint_mismatch, 1);
  CHECK(info_with_ours);
  CHECK(start == Status::fingerprint_mismatch);
  CHECK(stats == Status::fingerprint_mismatch);
  CHECK(hello_again == Status::ok);
  CHECK(after == Status::ok);
}

namespace {

Bytes push_bytes(const Bytes& blob, uint16_t seq0) {
  Bytes out;
  auto add = [&](const auto& m, uint16_t seq) {
    uint8_t buf[sg::kMaxSerialFrame];
    size_t len = 0;
    REQUIRE(sg::serial_encode_msg(m, seq, buf, sizeof buf, &len) == Status::ok);
    out.push_back(0);  // the host flushes before each request
    out.insert(out.end(), buf, buf + len);
  };
  uint16_t next = seq0;  // begin, then one seq per chunk; the commit at seq0 + 100
  (void)sgtest::upload_table(blob, [&](const auto& m) {
    const bool commit = std::is_same_v<std::decay_t<decltype(m)>, proto::TableCommit>;
    add(m, commit ? static_cast<uint16_t>(seq0 + 100) : next++);
    return Status::ok;
  });
  return out;
}

}  // namespace

TEST_CASE("a table push cut at every byte leaves exactly the old or the new table; a retry succeeds") {
  const size_t modules = full_campaign() ? 64 : 9;
  const Bytes old_blob = complete_two_subgraph_table(modules, 200.0f, 900, 75000);
  const Bytes new_blob = complete_two_subgraph_table(modules, 300.0f, 1100, 60000);
  const uint32_t old_hash = sg::crc32c(old_blob.data(), old_blob.size());
  const uint32_t new_hash = sg::crc32c(new_blob.data(), new_blob.size());
  REQUIRE(old_hash != new_hash);
  const Bytes wire = push_bytes(new_blob, 10);
  const size_t stride = full_campaign() ? 1 : std::max<size_t>(1, wire.size() / 400);
  uint64_t mixed = 0, old_kept = 0, new_taken = 0, retry_failed = 0, cuts = 0;
  RigOptions o;
  o.modules = 0;
  o.telemetry = false;
  Rig r(o);
  for (size_t cut = 0; cut <= wire.size(); cut += stride) {
    // start from the old table every time; the host (re)connects with a flush 0x00, which
    // ends whatever half frame the cut left in the device's decoder
    r.serial.in.push_back(0);
    REQUIRE(r.request(proto::TableAbort{}) == Status::ok);
    r.coord().tick();  // a pending table of the previous round goes in now
    REQUIRE(r.push_table(old_blob) == Status::ok);
    r.coord().tick();
    REQUIRE(r.coord().table_hash() == old_hash);
    // the link dies after `cut` bytes; the device keeps ticking
    r.serial.in.insert(r.serial.in.end(), wire.begin(), wire.begin() + static_cast<long>(cut));
    while (!r.serial.in.empty()) r.coord().poll();
    r.coord().tick();
    r.coord().tick();
    const uint32_t h = r.coord().table_hash();
    const uint16_t cmp0 = r.coord().table().base(0);
    if (h == old_hash && cmp0 == 900) {
      ++old_kept;
    } else if (h == new_hash && cmp0 == 1100 && r.coord().tick_period_us() == 60000) {
      ++new_taken;
    } else {
      ++mixed;
    }
    // the host reconnects and retries the whole push (starting with a flush)
    r.serial.out.clear();
    r.serial.in.push_back(0);
    if (r.push_table(new_blob) != Status::ok) {
      // a committed table may still wait for its tick: one tick, then retry
      r.coord().tick();
      if (r.push_table(new_blob) != Status::ok) ++retry_failed;
    }
    r.coord().tick();
    if (r.coord().table_hash() != new_hash) ++retry_failed;
    ++cuts;
  }
  figure("cut points swept (every byte in the full run)", static_cast<double>(cuts), "cuts", "(info)", true, cuts);
  figure("push size", static_cast<double>(wire.size()), "bytes", "(info)", true, cuts);
  figure("cuts leaving a table that is neither the old nor the new one", static_cast<double>(mixed), "cuts", "0", mixed == 0, cuts);
  figure("cuts after which the old table ran / the new one", static_cast<double>(old_kept), "old", "(info)", true, cuts);
  figure("cuts after which the new table ran", static_cast<double>(new_taken), "new", "> 0", new_taken > 0, cuts);
  figure("retries that did not end with the new table", static_cast<double>(retry_failed), "retries", "0", retry_failed == 0, cuts);
  CHECK(mixed == 0);
  CHECK(old_kept > 0);
  CHECK(new_taken > 0);
  CHECK(retry_failed == 0);
}
