#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "sg/learner.hpp"

using sg::proto::LearnerAction;
using sg::proto::LearnerEvent;

namespace {

constexpr uint32_t kPeriod = 1000;  // one check per step in these tests

sg::Learner make(std::vector<sg::LearnerCandidate> c, uint8_t lock_cycles = 2) {
  sg::Learner l;
  sg::LearnerConfig cfg;
  cfg.weight = 40.0f;
  cfg.period_us = kPeriod;
  cfg.lock_cycles = lock_cycles;
  REQUIRE(l.configure(cfg) == sg::Status::ok);
  uint16_t bad = 0;
  REQUIRE(l.add_candidates(true, c.data(), c.size(), 10, &bad) == sg::Status::ok);
  REQUIRE(l.start() == sg::Status::ok);
  return l;
}

std::vector<LearnerEvent> step(sg::Learner& l, float error, uint32_t tick = 0, uint32_t elapsed = kPeriod) {
  LearnerEvent ev[sg::Learner::kMaxEventsPerStep];
  const size_t n = l.step(tick, elapsed, error, ev, sg::Learner::kMaxEventsPerStep);
  return std::vector<LearnerEvent>(ev, ev + n);
}

}  // namespace

TEST_CASE("learner: untried first in order, keep on positive reward, remove otherwise, then UCB") {
  sg::Learner l = make({{0, 1, 1}, {2, 3, -1}, {4, 5, 1}});
  auto ev = step(l, 2.0f, 10);
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].action == LearnerAction::try_link);
  CHECK(ev[0].candidate == 0);
  CHECK(ev[0].tick == 10);
  CHECK(ev[0].decision == 0);
  CHECK(l.link_active(0));

  ev = step(l, -1.5f);  // |2.0| - |-1.5| = 0.5 > 0: keep, then try candidate 1
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].action == LearnerAction::keep);
  CHECK(ev[0].candidate == 0);
  CHECK(ev[0].reward == doctest::Approx(0.5f));
  CHECK(ev[0].error_before_rad == doctest::Approx(2.0f));
  CHECK(ev[0].error_after_rad == doctest::Approx(1.5f));
  CHECK(ev[0].positive == 1);
  CHECK(ev[1].action == LearnerAction::try_link);
  CHECK(ev[1].candidate == 1);
  CHECK(ev[1].negative == 1);
  CHECK(ev[1].decision == 2);

  ev = step(l, 1.8f);  // reward -0.3: remove 1, try 2
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].action == LearnerAction::remove);
  CHECK(ev[0].candidate == 1);
  CHECK_FALSE(l.link_active(1));
  CHECK(ev[1].candidate == 2);

  ev = step(l, 1.8f);  // reward 0 counts as not positive: removed
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].action == LearnerAction::remove);
  CHECK(ev[0].reward == 0.0f);
  // all tried; 0 is active so not eligible; UCB_1 = -0.3 + c sqrt(ln 3), UCB_2 = 0 + c sqrt(ln 3): 2 wins
  const double bonus = 0.5 * std::sqrt(std::log(3.0) / 1.0);
  CHECK(l.mean_reward(2) + bonus > l.mean_reward(1) + bonus);
  CHECK(ev[1].action == LearnerAction::try_link);
  CHECK(ev[1].candidate == 2);
  CHECK(l.tries(2) == 1);

  // extra edges: the kept positive link, both directions, +|g|
  sg::ExtraEdge e[8];
  l.stop();  // the untested trial of 2 is dropped
  CHECK_FALSE(l.link_active(2));
  REQUIRE(l.extra_edges(e, 8) == 2);
  CHECK(e[0].src == 0);
  CHECK(e[0].dst == 1);
  CHECK(e[0].weight == 40.0f);
  CHECK(e[1].src == 1);
  CHECK(e[1].dst == 0);
}

TEST_CASE("learner: UCB ties go to the lowest index") {
  sg::Learner l = make({{0, 1, 1}, {2, 3, 1}, {4, 5, -1}});
  step(l, 2.0f);                     // try 0
  step(l, 2.0f);                     // remove 0 (reward 0), try 1
  step(l, 2.0f);                     // remove 1, try 2
  auto ev = step(l, 2.0f);           // remove 2; all three equal mean 0 and N 1: tie
  REQUIRE(ev.size() == 2);
  CHECK(ev[1].candidate == 0);
  ev = step(l, 2.5f);                // remove 0 (reward -0.5): now 1 and 2 tie above 0
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].reward == doctest::Approx(-0.5f));
  CHECK(ev[1].candidate == 1);
}

TEST_CASE("learner: lock-in needs two consecutive checks below epsilon, activation suspended meanwhile") {
  sg::Learner l = make({{0, 1, 1}, {2, 3, 1}});
  step(l, 1.0f);                     // try 0
  auto ev = step(l, 0.3f);           // keep 0 (reward 0.7), below epsilon: confirm, no new trial
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].action == LearnerAction::keep);
  CHECK(ev[1].action == LearnerAction::confirm);
  CHECK_FALSE(l.link_active(1));
  CHECK_FALSE(l.locked());
  ev = step(l, -0.2f);               // second check below epsilon: lock
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].action == LearnerAction::lock);
  CHECK(ev[0].candidate == 0xFF);
  CHECK(l.locked());
  CHECK_FALSE(l.running());
  CHECK(step(l, 2.0f).empty());      // locked: no more decisions
  CHECK(l.link_active(0));
}

TEST_CASE("learner: a coincidence that does not last unlocks and the search resumes") {
  sg::Learner l = make({{0, 1, 1}, {2, 3, -1}});
  auto ev = step(l, 0.4f);           // first check already below epsilon: confirm
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].action == LearnerAction::confirm);
  ev = step(l, 1.2f);                // left epsilon: unlock, then try 0
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].action == LearnerAction::unlock);
  CHECK(ev[1].action == LearnerAction::try_link);
  CHECK(ev[1].candidate == 0);
  ev = step(l, 0.45f);               // keep 0, confirm (count restarts at 1)
  REQUIRE(ev.size() == 2);
  CHECK(ev[1].action == LearnerAction::confirm);
  CHECK_FALSE(l.locked());
}

TEST_CASE("learner: lock_cycles is configurable") {
  sg::Learner l = make({{0, 1, 1}}, 3);
  CHECK(step(l, 0.1f)[0].action == LearnerAction::confirm);
  CHECK(step(l, 0.1f)[0].action == LearnerAction::confirm);
  CHECK(step(l, 0.1f)[0].action == LearnerAction::lock);
}

TEST_CASE("learner: the decision period is counted in device time") {
  sg::Learner l;
  sg::LearnerConfig cfg;  // defaults: 1.35 s
  REQUIRE(l.configure(cfg) == sg::Status::ok);
  const sg::LearnerCandidate c[2] = {{0, 1, 1}, {2, 3, 1}};
  uint16_t bad = 0;
  REQUIRE(l.add_candidates(false, c, 2, 4, &bad) == sg::Status::ok);
  REQUIRE(l.start() == sg::Status::ok);
  LearnerEvent ev[3];
  CHECK(l.step(0, 75000, 2.0f, ev, 3) == 1);  // first check right after start
  int ticks = 0;
  size_t n = 0;
  do {
    ++ticks;
    n = l.step(ticks, 75000, 1.0f, ev, 3);
  } while (n == 0 && ticks < 100);
  CHECK(ticks == 18);  // 1.35 s / 75 ms
}

TEST_CASE("learner: bad candidates and configs are refused and change nothing") {
  sg::Learner l;
  uint16_t bad = 0;
  const sg::LearnerCandidate ok[1] = {{0, 1, 1}};
  REQUIRE(l.add_candidates(false, ok, 1, 4, &bad) == sg::Status::ok);
  const sg::LearnerCandidate c[4] = {{2, 3, 1}, {1, 3, 1}, {0, 5, 1}, {0, 3, 2}};
  CHECK(l.add_candidates(true, c, 4, 4, &bad) == sg::Status::learner_bad_candidate);
  CHECK(bad == 1);  // left node must be even
  CHECK(l.candidate_count() == 1);
  const sg::LearnerCandidate c2[1] = {{0, 3, 0}};
  CHECK(l.add_candidates(false, c2, 1, 4, &bad) == sg::Status::learner_bad_candidate);
  CHECK(bad == 0);
  sg::LearnerConfig cfg;
  cfg.epsilon_rad = std::numeric_limits<float>::quiet_NaN();
  CHECK(l.configure(cfg) == sg::Status::bad_field);
  cfg = sg::LearnerConfig{};
  cfg.lock_cycles = 0;
  CHECK(l.configure(cfg) == sg::Status::bad_field);
  CHECK(l.config().lock_cycles == 2);
  sg::Learner empty;
  CHECK(empty.start() == sg::Status::bad_state);
}
