// One tick of the law in the chosen arithmetic (see law_engine.hpp).
#include "sg/law_engine.hpp"

#include "sg/fast_math.hpp"

namespace sg {
#if SG_HAS_FIXED_LAW
namespace {

// Bound on the learned links' |weight| entering one node: each candidate
// adds at most one edge into a given node, all of the configured weight.
float extra_bound(const Learner& learner) {
  return learner.config().weight * static_cast<float>(learner.candidate_count());
}

}  // namespace
#endif

Status LawEngine::set_arithmetic(LawArithmetic a) {
  if (a == LawArithmetic::fixed_q14 && !SG_HAS_FIXED_LAW) return Status::unsupported;
  if (a != LawArithmetic::float32 && a != LawArithmetic::fixed_q14) return Status::bad_field;
  arith_ = a;
  return Status::ok;
}

Status LawEngine::set_compare(bool on) {
  if (on && !SG_HAS_FIXED_LAW) return Status::unsupported;
  compare_ = on;
  cmp_stats_ = LawComparison{};
  return Status::ok;
}

void LawEngine::prepare(const GraphTable& table, const Learner& learner) {
#if SG_HAS_FIXED_LAW
  fixed_.prepare(table, extra_bound(learner));
#else
  (void)table;
  (void)learner;
#endif
}

void LawEngine::float_tick(const GraphTable& table, const LawInputs& in, uint16_t* cmp_out, OrderParams* order) {
  const size_t nodes = table.nodes();
  for (size_t i = 0; i < nodes; ++i) {
    if (in.known[i] != 0) {
      const SinCos sc = sincos_counts(in.angle_counts[i]);
      phase_.sin_v[i] = sc.s;
      phase_.cos_v[i] = sc.c;
    } else {
      phase_.sin_v[i] = 0.0f;  // pulls on nobody
      phase_.cos_v[i] = 0.0f;
    }
  }
  if (in.drive) compute_law(table, phase_, in.extra, in.extra_count, in.hold_base, cmp_out);
  *order = compute_order(phase_, in.in_order, nodes);
}

void LawEngine::fixed_tick(const GraphTable& table, const LawInputs& in, uint16_t* cmp_out, OrderParams* order) {
#if SG_HAS_FIXED_LAW
  const size_t nodes = table.nodes();
  for (size_t i = 0; i < nodes; ++i) {
    if (in.known[i] != 0) {
      fixed_phase_.v[i] = sincos_q14(in.angle_counts[i]);
    } else {
      fixed_phase_.v[i] = SinCosQ14{0, 0};  // pulls on nobody
    }
  }
  if (in.drive) {
    const size_t n = fixed_.quantize_extras(in.extra, in.extra_count, fixed_extra_, 2 * kMaxCandidates);
    fixed_.compute(table, fixed_phase_, fixed_extra_, n, in.hold_base, cmp_out);
  }
  *order = compute_order_fixed(fixed_phase_, in.in_order, nodes);
#else
  float_tick(table, in, cmp_out, order);
#endif
}

void LawEngine::tick(const GraphTable& table, const LawInputs& in, uint16_t* cmp_out, OrderParams* order) {
  for (size_t i = 0; i < kMaxNodes; ++i) cmp_out[i] = 0;
  if (arith_ == LawArithmetic::fixed_q14) {
    fixed_tick(table, in, cmp_out, order);
  } else {
    float_tick(table, in, cmp_out, order);
  }
#if SG_HAS_FIXED_LAW
  if (!compare_ || !in.drive) return;
  // The other arithmetic into the shadow comparators; the order parameters
  // of the chosen one stay what the tick reports.
  for (size_t i = 0; i < kMaxNodes; ++i) shadow_[i] = 0;
  OrderParams unused;
  if (arith_ == LawArithmetic::fixed_q14) {
    float_tick(table, in, shadow_, &unused);
  } else {
    fixed_tick(table, in, shadow_, &unused);
  }
  uint32_t worst = 0;
  for (size_t i = 0; i < table.nodes(); ++i) {
    const uint32_t d = cmp_out[i] > shadow_[i] ? cmp_out[i] - shadow_[i] : shadow_[i] - cmp_out[i];
    if (d > worst) worst = d;
  }
  ++cmp_stats_.ticks;
  if (worst != 0) ++cmp_stats_.ticks_differing;
  if (worst > cmp_stats_.max_difference) cmp_stats_.max_difference = worst;
#endif
}

}  // namespace sg
