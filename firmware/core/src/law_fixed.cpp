// The integer law's per-tick path. Nothing in this file touches a float: the
// cross check refuses a soft-float call from this object, so the chip's
// tick cost stays integer-only.
#include "sg/law_fixed.hpp"

namespace sg {
namespace {

// sin(pi/2 * k/256) in Q14 for k = 0..256, computed by the compiler from a
// Taylor series in double (exact to well below one Q14 step), so the table
// is the same bits on every build.
struct QuarterWave {
  int16_t v[257];
};

constexpr double taylor_sin(double x) {
  double term = x;
  double sum = x;
  for (int n = 1; n < 12; ++n) {
    term *= -x * x / static_cast<double>((2 * n) * (2 * n + 1));
    sum += term;
  }
  return sum;
}

constexpr QuarterWave make_quarter_wave() {
  QuarterWave q{};
  constexpr double kHalfPi = 1.57079632679489661923;
  for (int k = 0; k <= 256; ++k) {
    const double s = taylor_sin(kHalfPi * static_cast<double>(k) / 256.0) * 16384.0;
    q.v[k] = static_cast<int16_t>(s + 0.5);
  }
  return q;
}

constexpr QuarterWave kQuarter = make_quarter_wave();
static_assert(kQuarter.v[0] == 0 && kQuarter.v[256] == kQ14One, "quarter wave ends at 0 and 1.0");

// sin over the first quadrant: 8 bits of table index, 6 bits of interpolation.
int32_t quarter_sin(uint32_t f14) {  // f14 in [0, 16384]
  const uint32_t k = f14 >> 6;
  const int32_t frac = static_cast<int32_t>(f14 & 63u);
  if (k >= 256) return kQ14One;
  const int32_t a = kQuarter.v[k];
  const int32_t b = kQuarter.v[k + 1];
  return a + (((b - a) * frac + 32) >> 6);
}

uint16_t round_to_comparator(int64_t total, int shift) {
  // total = (base + coupling) * 2^shift; round half up like the float law.
  if (total <= 0) return 0;
  const int64_t v = (total + (int64_t{1} << (shift - 1))) >> shift;
  return v >= kTop ? kTop : static_cast<uint16_t>(v);
}

}  // namespace

SinCosQ14 sincos_q14(uint16_t counts) {
  const uint32_t quadrant = counts >> 14;
  const uint32_t f = counts & 0x3FFFu;
  const int32_t s = quarter_sin(f);
  const int32_t c = quarter_sin(16384u - f);
  switch (quadrant) {
    case 0: return {static_cast<int16_t>(s), static_cast<int16_t>(c)};
    case 1: return {static_cast<int16_t>(c), static_cast<int16_t>(-s)};
    case 2: return {static_cast<int16_t>(-s), static_cast<int16_t>(-c)};
    default: return {static_cast<int16_t>(-c), static_cast<int16_t>(s)};
  }
}

void FixedLaw::compute(const GraphTable& table, const FixedPhase& phase, const FixedExtraEdge* extra, size_t extra_count,
                       const uint8_t* hold_base, uint16_t* cmp_out) const {
  const size_t nodes = table.nodes();
  const uint16_t* row = table.row_begin();
  const uint8_t* src = table.src();
  const SinCosQ14* pv = phase.v;
  int32_t acc_s[kMaxNodes];
  int32_t acc_c[kMaxNodes];
  for (size_t i = 0; i < nodes; ++i) {
    int32_t a = 0;
    int32_t b = 0;
    // The tick's hot loop (every edge): unrolled so the loop's own counting
    // is paid once per four edges.
#pragma GCC unroll 4
    for (size_t e = row[i]; e < row[i + 1]; ++e) {
      const SinCosQ14 p = pv[src[e]];
      a += w_q_[e] * p.s;
      b += w_q_[e] * p.c;
    }
    acc_s[i] = a;
    acc_c[i] = b;
  }
  for (size_t k = 0; k < extra_count; ++k) {
    const FixedExtraEdge& x = extra[k];
    if (x.src >= nodes || x.dst >= nodes) continue;
    acc_s[x.dst] += x.weight_q * pv[x.src].s;
    acc_c[x.dst] += x.weight_q * pv[x.src].c;
  }
  const int shift = frac_bits_ + 28;  // Q(F) * Q14 * Q14
  for (size_t i = 0; i < nodes; ++i) {
    const uint16_t base = table.base(i);
    if (hold_base != nullptr && hold_base[i] != 0) {
      cmp_out[i] = base;
      continue;
    }
    const int64_t coupling = int64_t{pv[i].c} * acc_s[i] - int64_t{pv[i].s} * acc_c[i];
    cmp_out[i] = round_to_comparator((int64_t{base} << shift) + coupling, shift);
  }
}

namespace {

// atan(2^-i) in units of 2^-32 turn, for the CORDIC below, computed by the
// compiler from a series in double (exact to well below one unit).
struct AtanTable {
  uint32_t v[kCordicSteps];
};

constexpr double atan_series(double x) {  // |x| <= 1/2 after the first entry
  double term = x;
  double sum = x;
  for (int n = 1; n < 40; ++n) {
    term *= -x * x;
    sum += term / static_cast<double>(2 * n + 1);
  }
  return sum;
}

constexpr AtanTable make_atan_table() {
  AtanTable t{};
  constexpr double kTurn = 4294967296.0;
  constexpr double kTwoPiD = 6.28318530717958647692;
  t.v[0] = 536870912u;  // atan(1) = 1/8 turn
  double x = 0.5;
  for (int i = 1; i < kCordicSteps; ++i) {
    t.v[i] = static_cast<uint32_t>(atan_series(x) / kTwoPiD * kTurn + 0.5);
    x *= 0.5;
  }
  return t;
}

constexpr AtanTable kAtan = make_atan_table();
// 2^30 / K, K = prod sqrt(1 + 2^-2i) = 1.6467602581210654 (the CORDIC gain for
// kCordicSteps >= 20, equal to the limit within 2^-40).
constexpr uint32_t kInvGainQ30 = 652032874u;

}  // namespace

static_assert(kMaxNodes / 2 * kQ14One <= (1 << 20), "one side's Q14 sums must stay within 2^20 for the CORDIC's headroom");

OrderCounts order_counts_q14(int32_t sin_sum, int32_t cos_sum, uint16_t count) {
  if (count == 0) return {0, 0};
  // Vectoring mode: rotate (cos_sum, sin_sum) onto the x axis; the angle
  // turned is atan2 (kept modulo one turn in a uint32, so no wrap logic), the
  // x left is the length times the gain K. |sums| <= 64 * 2^14 = 2^20 and
  // the length grows by K < 2: shifting up by 9 leaves a bit of headroom.
  int32_t x = cos_sum * 512;
  int32_t y = sin_sum * 512;
  uint32_t z = 0;
  if (x < 0) {  // into the right half-plane first: the steps cover +-99 degrees
    x = -x;
    y = -y;
    z = 2147483648u;
  }
  for (int i = 0; i < kCordicSteps; ++i) {
    const int32_t dx = y >> i;
    const int32_t dy = x >> i;
    if (y > 0) {
      x += dx;
      y -= dy;
      z += kAtan.v[i];
    } else {
      x -= dx;
      y += dy;
      z -= kAtan.v[i];
    }
  }
  // |sum| in Q14 units is x / K / 2^9; keep 11 more bits of it (<= 2^31, since
  // |sum| <= 2^20) so that dividing by count loses nothing that shows in r.
  const uint32_t len_q14_x2048 = static_cast<uint32_t>((static_cast<uint64_t>(static_cast<uint32_t>(x)) * kInvGainQ30) >> 28);
  const uint32_t per_node = len_q14_x2048 / count;
  // r = per_node / 2^11 / 2^14 in R_COUNTS, rounded.
  const uint64_t r = (static_cast<uint64_t>(per_node) * 65535u + (uint64_t{1} << 24)) >> 25;
  OrderCounts o;
  o.r_counts = static_cast<uint16_t>(r > 65535u ? 65535u : r);
  o.psi_counts = static_cast<uint16_t>((z + 32768u) >> 16);
  return o;
}

OrderSumsQ14 order_sums_q14(const FixedPhase& phase, const uint8_t* include, size_t node_count) {
  // Left (even) and right (odd) nodes a pair at a time: each sum stays in a
  // register instead of being picked by the node's side on every node.
  const size_t n = node_count < kMaxNodes ? node_count : kMaxNodes;
  int32_t s0 = 0, c0 = 0, s1 = 0, c1 = 0;
  uint32_t n0 = 0, n1 = 0;
  for (size_t i = 0; i < n; i += 2) {
    if (include == nullptr || include[i] != 0) {
      s0 += phase.v[i].s;
      c0 += phase.v[i].c;
      ++n0;
    }
    if (i + 1 < n && (include == nullptr || include[i + 1] != 0)) {
      s1 += phase.v[i + 1].s;
      c1 += phase.v[i + 1].c;
      ++n1;
    }
  }
  return OrderSumsQ14{{s0, s1}, {c0, c1}, {static_cast<uint16_t>(n0), static_cast<uint16_t>(n1)}};
}

}  // namespace sg
