// The law as the coordinator runs it each tick: which arithmetic (float, or
// the integer law of law_fixed.hpp on chips without an FPU), the per-node
// phase vectors, the comparators and the order parameters, and an optional
// side-by-side run of the other arithmetic that records how far the two ever
// differ (the emulator uses it to show the integer law's accuracy on whole
// experiments).
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/capacity.hpp"
#include "sg/graph_table.hpp"
#include "sg/law.hpp"
#include "sg/law_fixed.hpp"
#include "sg/learner.hpp"
#include "sg/order.hpp"
#include "sg/proto/status.hpp"

namespace sg {

/// What one tick of the law reads.
struct LawInputs {
  const uint16_t* angle_counts;  ///< latest angle per node, ANGLE_COUNTS
  const uint8_t* known;          ///< known[i] != 0: node i's angle takes part
  const ExtraEdge* extra;        ///< learned links' directed edges
  size_t extra_count;
  const uint8_t* hold_base;      ///< hold_base[i] != 0: node i gets its base
  const uint8_t* in_order;       ///< nodes counted in the order parameters
  bool drive;                    ///< false: every comparator is 0 (stopped, estop)
};

/// Largest difference between the two arithmetics seen by compare mode.
struct LawComparison {
  uint32_t ticks = 0;            ///< ticks computed both ways
  uint32_t ticks_differing = 0;  ///< ticks where some node's comparator differed
  uint32_t max_difference = 0;   ///< largest |fixed - float| of one node, comparator counts
};

class LawEngine {
 public:
  /// Fails with unsupported when this build has no integer law (a chip with
  /// an FPU keeps the float law only, to save its RAM).
  [[nodiscard]] Status set_arithmetic(LawArithmetic a);
  LawArithmetic arithmetic() const { return arith_; }
  /// Also run the other arithmetic each tick and record the differences
  /// (unsupported without the integer law).
  [[nodiscard]] Status set_compare(bool on);
  const LawComparison& comparison() const { return cmp_stats_; }

  /// After a table swap or a change of the learned links' weight or
  /// candidates: requantizes the integer law's weights.
  void prepare(const GraphTable& table, const Learner& learner);

  /// One tick: comparators into cmp_out[0..kMaxNodes) (0 past the table's
  /// nodes), order parameters into *order.
  void tick(const GraphTable& table, const LawInputs& in, uint16_t* cmp_out, OrderParams* order);

 private:
  void float_tick(const GraphTable& table, const LawInputs& in, uint16_t* cmp_out, OrderParams* order);
  void fixed_tick(const GraphTable& table, const LawInputs& in, uint16_t* cmp_out, OrderParams* order);

  LawArithmetic arith_ = capacity::kActive.law;
  bool compare_ = false;
  LawComparison cmp_stats_;
  PhaseVectors phase_ = {};
#if SG_HAS_FIXED_LAW
  FixedLaw fixed_;
  FixedPhase fixed_phase_ = {};
  FixedExtraEdge fixed_extra_[2 * kMaxCandidates] = {};
  uint16_t shadow_[kMaxNodes] = {};
#endif
};

}  // namespace sg
