// CBE edge learner: see learner.hpp for the decision rules.
#include "sg/learner.hpp"

#include "sg/fast_math.hpp"

namespace sg {

Status Learner::configure(const LearnerConfig& cfg) {
  const bool ok = is_finite(cfg.target_rad) && is_finite(cfg.weight) && cfg.weight >= 0.0f &&
                  cfg.weight <= static_cast<float>(proto::kMaxAbsWeight) && cfg.period_us > 0 &&
                  is_finite(cfg.epsilon_rad) && cfg.epsilon_rad > 0.0f && is_finite(cfg.ucb_c) &&
                  cfg.ucb_c >= 0.0f && cfg.lock_cycles >= 1;
  if (!ok) return Status::bad_field;
  cfg_ = cfg;
  return Status::ok;
}

Status Learner::add_candidates(bool clear, const LearnerCandidate* c, size_t n, size_t node_count,
                               uint16_t* bad_index) {
  *bad_index = 0xFFFF;
  const size_t have = clear ? 0 : n_candidates_;
  if (have + n > kMaxCandidates) {
    *bad_index = static_cast<uint16_t>(kMaxCandidates - have);
    return Status::learner_bad_candidate;
  }
  for (size_t i = 0; i < n; ++i) {
    const bool ok = (c[i].left % 2 == 0) && (c[i].right % 2 == 1) && c[i].left < node_count &&
                    c[i].right < node_count && (c[i].sign == 1 || c[i].sign == -1);
    if (!ok) {
      *bad_index = static_cast<uint16_t>(i);
      return Status::learner_bad_candidate;
    }
  }
  if (clear) {
    clear_links();
    n_candidates_ = 0;
  }
  for (size_t i = 0; i < n; ++i) {
    const size_t k = n_candidates_++;
    cand_[k] = c[i];
    active_[k] = 0;
    tries_[k] = 0;
    reward_sum_[k] = 0.0f;
  }
  return Status::ok;
}

Status Learner::start() {
  if (n_candidates_ == 0) return Status::bad_state;
  running_ = true;
  locked_ = false;
  confirm_count_ = 0;
  decisions_ = 0;
  elapsed_us_ = cfg_.period_us;  // the first check runs at the next step
  return Status::ok;
}

void Learner::stop() {
  running_ = false;
  confirm_count_ = 0;
  if (trial_ >= 0) active_[trial_] = 0;  // never evaluated: not learned
  trial_ = -1;
}

void Learner::clear_links() {
  for (size_t i = 0; i < kMaxCandidates; ++i) {
    active_[i] = 0;
    tries_[i] = 0;
    reward_sum_[i] = 0.0f;
  }
  trial_ = -1;
  trials_done_ = 0;
  confirm_count_ = 0;
  locked_ = false;
  decisions_ = 0;
  elapsed_us_ = cfg_.period_us;
}

uint8_t Learner::positive_links() const {
  uint8_t n = 0;
  for (size_t i = 0; i < n_candidates_; ++i) n += (active_[i] && cand_[i].sign > 0) ? 1 : 0;
  return n;
}

uint8_t Learner::negative_links() const {
  uint8_t n = 0;
  for (size_t i = 0; i < n_candidates_; ++i) n += (active_[i] && cand_[i].sign < 0) ? 1 : 0;
  return n;
}

float Learner::mean_reward(size_t i) const {
  if (i >= n_candidates_ || tries_[i] == 0) return 0.0f;
  return reward_sum_[i] / static_cast<float>(tries_[i]);
}

int Learner::select_candidate() const {
  // Untried candidates first, in index order (active links are not re-tried:
  // activating one that is already on would change nothing).
  for (size_t i = 0; i < n_candidates_; ++i) {
    if (!active_[i] && tries_[i] == 0) return static_cast<int>(i);
  }
  const float log_t = ln_f(static_cast<float>(trials_done_));
  int best = -1;
  float best_ucb = 0.0f;
  for (size_t i = 0; i < n_candidates_; ++i) {
    if (active_[i]) continue;
    const float ucb = mean_reward(i) + cfg_.ucb_c * sqrt_f(log_t / static_cast<float>(tries_[i]));
    if (best < 0 || ucb > best_ucb) {  // strict: ties keep the lowest index
      best = static_cast<int>(i);
      best_ucb = ucb;
    }
  }
  return best;
}

void Learner::emit(proto::LearnerEvent* out, size_t cap, size_t* n, uint32_t tick, uint8_t cand,
                   proto::LearnerAction action, float reward, float before, float after) {
  proto::LearnerEvent ev{};
  ev.decision = decisions_++;
  ev.tick = tick;
  ev.candidate = cand;
  ev.action = action;
  ev.reward = reward;
  ev.error_before_rad = before;
  ev.error_after_rad = after;
  ev.positive = positive_links();
  ev.negative = negative_links();
  if (*n < cap) out[(*n)++] = ev;
}

size_t Learner::step(uint32_t tick, uint32_t elapsed_us, float error_rad, proto::LearnerEvent* out, size_t cap) {
  last_error_rad_ = is_finite(error_rad) ? error_rad : 0.0f;
  if (!running_) return 0;
  elapsed_us_ += elapsed_us;
  if (elapsed_us_ < cfg_.period_us) return 0;
  elapsed_us_ = 0;

  size_t n = 0;
  const float now_abs = abs_f(last_error_rad_);
  if (trial_ >= 0) {
    const size_t l = static_cast<size_t>(trial_);
    const float reward = trial_before_abs_ - now_abs;
    ++tries_[l];
    reward_sum_[l] += reward;
    ++trials_done_;
    const bool keep = reward > 0.0f;
    active_[l] = keep ? 1 : 0;
    trial_ = -1;
    emit(out, cap, &n, tick, static_cast<uint8_t>(l), keep ? proto::LearnerAction::keep : proto::LearnerAction::remove,
         reward, trial_before_abs_, now_abs);
  }
  if (now_abs < cfg_.epsilon_rad) {
    ++confirm_count_;
    if (confirm_count_ >= cfg_.lock_cycles) {
      locked_ = true;
      running_ = false;
      emit(out, cap, &n, tick, 0xFF, proto::LearnerAction::lock, 0.0f, now_abs, now_abs);
    } else {
      emit(out, cap, &n, tick, 0xFF, proto::LearnerAction::confirm, 0.0f, now_abs, now_abs);
    }
    return n;
  }
  if (confirm_count_ > 0) {
    confirm_count_ = 0;
    emit(out, cap, &n, tick, 0xFF, proto::LearnerAction::unlock, 0.0f, now_abs, now_abs);
  }
  const int sel = select_candidate();
  if (sel < 0) return n;  // every candidate is an active link: nothing left to try
  active_[sel] = 1;
  trial_ = sel;
  trial_before_abs_ = now_abs;
  emit(out, cap, &n, tick, static_cast<uint8_t>(sel), proto::LearnerAction::try_link, 0.0f, now_abs, now_abs);
  return n;
}

size_t Learner::extra_edges(ExtraEdge* out, size_t cap) const {
  size_t n = 0;
  for (size_t i = 0; i < n_candidates_ && n + 2 <= cap; ++i) {
    if (!active_[i]) continue;
    const float w = static_cast<float>(cand_[i].sign) * cfg_.weight;
    out[n++] = ExtraEdge{cand_[i].left, cand_[i].right, w};
    out[n++] = ExtraEdge{cand_[i].right, cand_[i].left, w};
  }
  return n;
}

}  // namespace sg
