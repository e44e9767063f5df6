// The onboard edge learner: the paper's contextual-bandit edge selection (CBE,
// Materials and Methods), as pure logic fed one phase error per control tick.
//
// Every decision period (1.35 s of device time, counted in ticks) a check runs:
//  1. If a candidate link was being tried, its reward |D_before| - |D_now| is
//     recorded; reward > 0 keeps the link, otherwise it is removed.
//  2. If |D_now| < epsilon the learner is confirming (activation suspended);
//     after lock_cycles consecutive checks below epsilon it locks in and stops
//     deciding. Leaving epsilon while confirming emits `unlock`.
//  3. Otherwise a candidate that is not currently active is tried: untried
//     ones first in index order, then the highest UCB = mean reward +
//     c * sqrt(ln t / N_l) (t = trials evaluated so far), ties to the lowest index.
// Each action is one decision and one event (so a check can emit up to three:
// keep/remove, unlock, try_link). A learned link (L, R, s) acts as the two
// directed edges L->R and R->L of weight s * |g|, on top of the table.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/config.hpp"
#include "sg/law.hpp"
#include "sg/proto/messages.hpp"
#include "sg/proto/status.hpp"

namespace sg {

struct LearnerConfig {
  float target_rad = 0.0f;     ///< phi_t
  float weight = 0.0f;         ///< |g|, comparator units
  uint32_t period_us = 1350000;
  float epsilon_rad = 0.5f;
  float ucb_c = 0.5f;
  uint8_t lock_cycles = 2;
};

struct LearnerCandidate {
  uint8_t left;   ///< a left node (even)
  uint8_t right;  ///< a right node (odd)
  int8_t sign;    ///< +1 or -1
};

class Learner {
 public:
  /// Events one step() can emit at most.
  static constexpr size_t kMaxEventsPerStep = 3;

  /// Rejects non-finite or out-of-range constants with bad_field (nothing changes).
  [[nodiscard]] Status configure(const LearnerConfig& cfg);
  const LearnerConfig& config() const { return cfg_; }

  /// Appends candidates (after emptying the set if clear). Every candidate is
  /// checked first (left even, right odd, both < node_count, sign +-1, room);
  /// on failure nothing changes and *bad_index names the offending entry.
  [[nodiscard]] Status add_candidates(bool clear, const LearnerCandidate* c, size_t n, size_t node_count,
                                      uint16_t* bad_index);

  /// Starts deciding (clears a previous lock); bad_state without candidates.
  [[nodiscard]] Status start();
  /// Stops deciding; learned links stay (an untested trial link is removed).
  void stop();
  /// Removes every learned link and resets the bandit statistics.
  void clear_links();

  /// One control tick of elapsed_us device time; error_rad is the wrapped
  /// phase error now. Writes up to kMaxEventsPerStep events, returns how many.
  size_t step(uint32_t tick, uint32_t elapsed_us, float error_rad, proto::LearnerEvent* out, size_t cap);

  bool running() const { return running_; }
  bool locked() const { return locked_; }
  uint16_t decisions() const { return decisions_; }
  size_t candidate_count() const { return n_candidates_; }
  const LearnerCandidate& candidate(size_t i) const { return cand_[i]; }
  bool link_active(size_t i) const { return i < n_candidates_ && active_[i] != 0; }
  uint8_t positive_links() const;
  uint8_t negative_links() const;
  uint16_t tries(size_t i) const { return i < n_candidates_ ? tries_[i] : 0; }
  float mean_reward(size_t i) const;
  float last_error_rad() const { return last_error_rad_; }

  /// Writes the directed edges of every active link (two per link), returns the count.
  size_t extra_edges(ExtraEdge* out, size_t cap) const;

 private:
  int select_candidate() const;
  void emit(proto::LearnerEvent* out, size_t cap, size_t* n, uint32_t tick, uint8_t cand, proto::LearnerAction action,
            float reward, float before, float after);

  LearnerConfig cfg_;
  LearnerCandidate cand_[kMaxCandidates] = {};
  uint8_t active_[kMaxCandidates] = {};
  uint16_t tries_[kMaxCandidates] = {};
  float reward_sum_[kMaxCandidates] = {};
  size_t n_candidates_ = 0;
  bool running_ = false;
  bool locked_ = false;
  int trial_ = -1;               ///< candidate under trial, -1 if none
  float trial_before_abs_ = 0.0f;
  uint8_t confirm_count_ = 0;
  uint32_t elapsed_us_ = 0;      ///< device time since the last check
  uint16_t decisions_ = 0;       ///< events emitted since start
  uint32_t trials_done_ = 0;     ///< UCB's t
  float last_error_rad_ = 0.0f;
};

}  // namespace sg
