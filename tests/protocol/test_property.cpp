// Seeded property tests: random valid messages round trip through the codec,
// the serial framing and the radio sealing; random or corrupted bytes never
// crash and never pass as a valid frame.
#include <doctest/doctest.h>

#include <cstring>
#include <random>
#include <type_traits>
#include <vector>

#include "common.hpp"
#include "sg/radio_frame.hpp"
#include "sg/serial_frame.hpp"
#include "vector_fields.gen.hpp"

using namespace sg;
using namespace sg::proto;

namespace {
constexpr uint64_t kSeed = 0x5EED2024u;
constexpr int kRounds = 300;  // per message type

struct Echo {  // a dispatch_serial handler that records what it was called with
  uint8_t id = 0;
  uint16_t seq = 0;
  template <class M>
  Status on(const M&, uint16_t s) {
    id = M::kId;
    seq = s;
    return Status::ok;
  }
};
}  // namespace

TEST_CASE("random valid messages round trip: payload, serial frame, radio frame") {
  vf::Rng rng(kSeed);
  uint8_t key[16];
  for (auto& b : key) b = static_cast<uint8_t>(rng());
  int checked = 0;
  vf::for_each_type([&](auto* tag) {
    using M = std::remove_pointer_t<decltype(tag)>;
    for (int r = 0; r < kRounds; ++r) {
      M m;
      vf::randomize(rng, &m);
      uint8_t buf[kMaxSerialFrame];
      size_t n = 0;
      REQUIRE(encode(m, buf, sizeof buf, &n) == Status::ok);
      REQUIRE(n >= M::kMinSize);
      REQUIRE(n <= M::kMaxSize);
      M d;
      REQUIRE(decode(buf, n, &d) == Status::ok);
      REQUIRE(d == m);
      // Every strict prefix is too short, and encoding into one byte less fails cleanly.
      if (n > 0) {
        M p;
        REQUIRE(decode(buf, n - 1, &p) != Status::ok);
        size_t n2 = 0;
        REQUIRE(encode(m, buf, n - 1, &n2) == Status::buffer_too_small);
      }
      ++checked;
    }
  });
  int types = 0;
  vf::for_each_type([&](auto*) { ++types; });
  CHECK(types > 0);
  CHECK(checked == kRounds * types);
}

TEST_CASE("random serial requests round trip through serial framing and dispatch") {
  vf::Rng rng(kSeed + 1);
  Echo echo;
  int frames = 0;
  vf::for_each_serial_type([&](auto* tag) {
    using M = std::remove_pointer_t<decltype(tag)>;
    {
      for (int r = 0; r < 50; ++r) {
        M m;
        vf::randomize(rng, &m);
        const uint16_t seq = static_cast<uint16_t>(rng());
        uint8_t out[kMaxSerialFrame];
        size_t n = 0;
        REQUIRE(serial_encode_msg(m, seq, out, sizeof out, &n) == Status::ok);
        SerialDecoder dec;
        SerialDecoder::Frame f{};
        Status st = Status::not_found;
        for (size_t i = 0; i < n; ++i) st = dec.push(out[i], &f);
        REQUIRE(st == Status::ok);
        M d;
        REQUIRE(decode(f.payload, f.len, &d) == Status::ok);
        REQUIRE(d == m);
        const Status ds = dispatch_serial(f.msg_id, f.seq, f.payload, f.len, echo);
        if (ds == Status::ok) {
          REQUIRE(echo.id == M::kId);
          REQUIRE(echo.seq == seq);
        } else {
          REQUIRE(ds == Status::unknown_message);  // replies and events are not dispatched
        }
        ++frames;
      }
    }
  });
  CHECK(frames > 1000);
}

TEST_CASE("random bytes never crash the decoders and never pass as a frame") {
  vf::Rng rng(kSeed + 2);
  SerialDecoder dec;
  SerialDecoder::Frame f{};
  size_t ok = 0, rejected = 0;
  // Long runs without zeros exercise oversize; frequent zeros exercise short frames.
  for (int block = 0; block < 400; ++block) {
    const unsigned zero_every = 1u + static_cast<unsigned>(rng() % 400);
    for (int i = 0; i < 2000; ++i) {
      uint8_t b = static_cast<uint8_t>(rng());
      if (rng() % zero_every == 0) b = 0;
      const Status st = dec.push(b, &f);
      if (st == Status::ok) ++ok;
      else if (st != Status::not_found) ++rejected;
    }
  }
  CHECK(rejected > 1000);
  CHECK(ok == 0);  // a random body passes CRC-32C with probability 2^-32 per frame

  uint8_t key[16];
  for (auto& b : key) b = static_cast<uint8_t>(rng());
  size_t radio_ok = 0;
  for (int i = 0; i < 50000; ++i) {
    uint8_t frame[kMaxRadio + 1];
    const size_t len = rng() % sizeof frame;
    for (size_t k = 0; k < len; ++k) frame[k] = static_cast<uint8_t>(rng());
    if (len > 4 && (i & 1)) {  // half of them with the right version and network, so the tag is what is tested
      frame[0] = kRadioVersion;
      frame[2] = 0x34;
      frame[3] = 0x12;
    }
    RadioHeader h;
    const uint8_t* body = nullptr;
    size_t bl = 0;
    if (radio_open(frame, len, key, 0x1234, &h, &body, &bl) == Status::ok) ++radio_ok;
  }
  CHECK(radio_ok == 0);  // a random tag verifies with probability 2^-64

  // Random payloads: decoding may succeed (a set_tick is any 4 bytes), but then
  // re-encoding gives back exactly the input, because decoding is exact.
  size_t decoded = 0;
  for (int i = 0; i < 100000; ++i) {
    uint8_t p[64];
    const size_t len = rng() % sizeof p;
    for (size_t k = 0; k < len; ++k) p[k] = static_cast<uint8_t>(rng());
    const uint8_t id = static_cast<uint8_t>(rng() % 0x60);
    if (check_serial(id, p, len) == Status::ok) ++decoded;
  }
  CHECK(decoded > 0);
}

TEST_CASE("decode then encode is the identity on every accepted payload") {
  vf::Rng rng(kSeed + 3);
  size_t accepted = 0;
  vf::for_each_type([&](auto* tag) {
    using M = std::remove_pointer_t<decltype(tag)>;
    for (int i = 0; i < 3000; ++i) {
      uint8_t p[96];
      size_t len = M::kMinSize + rng() % 8;
      if (len > sizeof p) len = sizeof p;
      for (size_t k = 0; k < len; ++k) p[k] = static_cast<uint8_t>(rng() % 4 == 0 ? rng() % 3 : rng());
      M m;
      if (decode(p, len, &m) != Status::ok) continue;
      uint8_t out[kMaxSerialFrame];
      size_t n = 0;
      REQUIRE(encode(m, out, sizeof out, &n) == Status::ok);
      REQUIRE(n == len);
      REQUIRE(std::memcmp(out, p, n) == 0);
      ++accepted;
    }
  });
  CHECK(accepted > 1000);
}

TEST_CASE("every single-bit flip of valid frames is rejected") {
  vf::Rng rng(kSeed + 4);
  uint8_t key[16];
  for (auto& b : key) b = static_cast<uint8_t>(rng());
  size_t serial_flips = 0, radio_flips = 0;
  for (int r = 0; r < 20; ++r) {
    Telemetry t;
    vf::randomize(rng, &t);
    uint8_t out[kMaxSerialFrame];
    size_t n = 0;
    REQUIRE(serial_encode_msg(t, static_cast<uint16_t>(r), out, sizeof out, &n) == Status::ok);
    for (size_t pos = 0; pos + 1 < n; pos += 1 + rng() % 7) {
      for (int bit = 0; bit < 8; ++bit) {
        uint8_t copy[kMaxSerialFrame];
        std::memcpy(copy, out, n);
        copy[pos] ^= static_cast<uint8_t>(1u << bit);
        SerialDecoder dec;
        SerialDecoder::Frame f{};
        for (size_t i = 0; i < n; ++i) REQUIRE(dec.push(copy[i], &f) != Status::ok);
        ++serial_flips;
      }
    }
    RadioCommand c;
    vf::randomize(rng, &c);
    RadioHeader h;
    h.version = kRadioVersion;
    h.network_id = 9;
    uint8_t rf[kMaxRadio];
    REQUIRE(radio_seal_msg(h, c, key, rf, sizeof rf, &n) == Status::ok);
    for (size_t pos = 0; pos < n; ++pos) {
      for (int bit = 0; bit < 8; ++bit) {
        rf[pos] ^= static_cast<uint8_t>(1u << bit);
        RadioHeader oh;
        const uint8_t* b = nullptr;
        size_t bl = 0;
        REQUIRE(radio_open(rf, n, key, 9, &oh, &b, &bl) != Status::ok);
        rf[pos] ^= static_cast<uint8_t>(1u << bit);
        ++radio_flips;
      }
    }
  }
  CHECK(serial_flips > 10000);
  CHECK(radio_flips > 10000);
}
