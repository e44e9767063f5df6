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
  const int16_t* sv = phase.sin_q14;
  const int16_t* cv = phase.cos_q14;
  int32_t acc_s[kMaxNodes];
  int32_t acc_c[kMaxNodes];
  for (size_t i = 0; i < nodes; ++i) {
    int32_t a = 0;
    int32_t b = 0;
    for (size_t e = row[i]; e < row[i + 1]; ++e) {
      const uint8_t j = src[e];
      a += w_q_[e] * sv[j];
      b += w_q_[e] * cv[j];
    }
    acc_s[i] = a;
    acc_c[i] = b;
  }
  for (size_t k = 0; k < extra_count; ++k) {
    const FixedExtraEdge& x = extra[k];
    if (x.src >= nodes || x.dst >= nodes) continue;
    acc_s[x.dst] += x.weight_q * sv[x.src];
    acc_c[x.dst] += x.weight_q * cv[x.src];
  }
  const int shift = frac_bits_ + 28;  // Q(F) * Q14 * Q14
  for (size_t i = 0; i < nodes; ++i) {
    const uint16_t base = table.base(i);
    if (hold_base != nullptr && hold_base[i] != 0) {
      cmp_out[i] = base;
      continue;
    }
    const int64_t coupling = int64_t{cv[i]} * acc_s[i] - int64_t{sv[i]} * acc_c[i];
    cmp_out[i] = round_to_comparator((int64_t{base} << shift) + coupling, shift);
  }
}

OrderSumsQ14 order_sums_q14(const FixedPhase& phase, const uint8_t* include, size_t node_count) {
  OrderSumsQ14 o{{0, 0}, {0, 0}, {0, 0}};
  for (size_t i = 0; i < node_count && i < kMaxNodes; ++i) {
    if (include != nullptr && include[i] == 0) continue;
    const size_t side = i & 1u;
    o.sin_sum[side] += phase.sin_q14[i];
    o.cos_sum[side] += phase.cos_q14[i];
    ++o.count[side];
  }
  return o;
}

}  // namespace sg
