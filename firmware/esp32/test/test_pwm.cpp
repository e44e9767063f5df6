// MCPWM driver: configuration, call order, comparator writes, clean failure.
#include <doctest/doctest.h>

#include "fake_idf.hpp"
#include "sg/proto/messages.hpp"
#include "sg_esp/pwm_mcpwm.hpp"

using namespace sg::esp;

namespace {

PwmConfig bench_config(BridgeMode mode) {
  PwmConfig c;
  c.group_id = 0;
  c.mode = mode;
  c.left = PwmLegPins{25, 26, false};
  c.right = PwmLegPins{32, 33, true};
  c.enable_gpio = 23;
  return c;
}

sgfake::Gen* generator_on(int gpio) {
  for (auto& g : sgfake::world().gens)
    if (g->cfg.gen_gpio_num == gpio) return g.get();
  return nullptr;
}

}  // namespace

TEST_CASE("pwm: one 20 MHz up-counting timer of 2000 ticks, comparators loaded at TEZ") {
  sgfake::reset();
  PwmHandle pwm = nullptr;
  REQUIRE(pwm_create(bench_config(BridgeMode::in1_in2), &pwm) == ESP_OK);
  auto& w = sgfake::world();

  REQUIRE(w.timers.size() == 1);
  const auto& t = w.timers[0]->cfg;
  CHECK(t.resolution_hz == 20000000u);
  CHECK(t.period_ticks == static_cast<uint32_t>(sg::proto::kTop));
  CHECK(t.count_mode == MCPWM_TIMER_COUNT_MODE_UP);
  CHECK(t.clk_src == MCPWM_TIMER_CLK_SRC_DEFAULT);
  CHECK(w.timers[0]->enabled);
  CHECK(w.timers[0]->running);
  // 20 MHz / 2000 ticks is the paper's 10 kHz.
  CHECK(t.resolution_hz / t.period_ticks == 10000u);

  REQUIRE(w.opers.size() == 2);
  for (auto& o : w.opers) {
    CHECK(o->timer == w.timers[0].get());
    CHECK(o->cfg.group_id == t.group_id);
  }
  REQUIRE(w.cmprs.size() == 2);
  for (auto& c : w.cmprs) {
    CHECK(c->cfg.flags.update_cmp_on_tez + 0u == 1u);
    CHECK(c->cfg.flags.update_cmp_on_tep + 0u == 0u);
    CHECK(c->cfg.flags.update_cmp_on_sync + 0u == 0u);
    CHECK(c->value == 0);
  }
  CHECK(w.opers[0].get() != w.opers[1].get());
  CHECK(w.cmprs[0]->oper != w.cmprs[1]->oper);
  CHECK(pwm_delete(pwm) == ESP_OK);
}

TEST_CASE("pwm: every generator goes HIGH at timer empty and LOW on its leg's compare") {
  sgfake::reset();
  PwmHandle pwm = nullptr;
  REQUIRE(pwm_create(bench_config(BridgeMode::in1_in2), &pwm) == ESP_OK);
  auto& w = sgfake::world();
  REQUIRE(w.gens.size() == 4);  // IN1 and IN2 of two legs
  for (auto& g : w.gens) {
    REQUIRE(g->timer_actions.size() == 1);
    CHECK(g->timer_actions[0].direction == MCPWM_TIMER_DIRECTION_UP);
    CHECK(g->timer_actions[0].event == MCPWM_TIMER_EVENT_EMPTY);
    CHECK(g->timer_actions[0].action == MCPWM_GEN_ACTION_HIGH);
    REQUIRE(g->compare_actions.size() == 1);
    CHECK(g->compare_actions[0].direction == MCPWM_TIMER_DIRECTION_UP);
    CHECK(g->compare_actions[0].action == MCPWM_GEN_ACTION_LOW);
    // The comparator belongs to the generator's own operator (its leg).
    auto* cmpr = reinterpret_cast<sgfake::Cmpr*>(g->compare_actions[0].comparator);
    CHECK(cmpr->oper == g->oper);
    CHECK(g->cfg.flags.invert_pwm + 0u == 0u);
  }
  // Left runs forward: PWM on IN1, IN2 held low. Right is reversed: PWM on IN2.
  CHECK(generator_on(25)->force_level == -1);
  CHECK(generator_on(26)->force_level == 0);
  CHECK(generator_on(26)->force_hold);
  CHECK(generator_on(33)->force_level == -1);
  CHECK(generator_on(32)->force_level == 0);
  CHECK(w.gpio_level[23] == 1);  // bridge enabled
  CHECK(pwm_delete(pwm) == ESP_OK);
  CHECK(w.gpio_level[23] == 0);
}

TEST_CASE("pwm: calls follow the order that works on ESP-IDF 5.x and 6.0") {
  sgfake::reset();
  PwmHandle pwm = nullptr;
  REQUIRE(pwm_create(bench_config(BridgeMode::in1_in2), &pwm) == ESP_OK);
  const char* order[] = {"mcpwm_new_timer",
                         "mcpwm_new_operator",
                         "mcpwm_operator_connect_timer",
                         "mcpwm_new_comparator",
                         "mcpwm_new_generator",
                         "mcpwm_generator_set_action_on_timer_event",
                         "mcpwm_generator_set_action_on_compare_event",
                         "mcpwm_comparator_set_compare_value",
                         "mcpwm_timer_enable",
                         "mcpwm_timer_start_stop"};
  size_t from = 0;
  for (const char* fn : order) {
    const long at = sgfake::find_call(fn, from);
    INFO("expected ", fn, " after call #", from);
    REQUIRE(at >= 0);
    from = static_cast<size_t>(at) + 1;
  }
  // No compare value or action before its operator is connected, and the
  // timer starts only after both legs are complete.
  const long last_gen = [] {
    long last = -1;
    for (long i = 0; (i = sgfake::find_call("mcpwm_new_generator", static_cast<size_t>(i))) >= 0; ++i) last = i;
    return last;
  }();
  const long enable = sgfake::find_call("mcpwm_timer_enable");
  REQUIRE(enable >= 0);
  REQUIRE(last_gen >= 0);
  CHECK(last_gen < enable);
  CHECK(sgfake::called_before("mcpwm_operator_connect_timer", "mcpwm_comparator_set_compare_value"));
  CHECK(sgfake::count_calls("mcpwm_timer_start_stop") == 1);
  CHECK(sgfake::called_before("mcpwm_timer_start_stop", "gpio_set_level"));
  CHECK(pwm_delete(pwm) == ESP_OK);
}

TEST_CASE("pwm: set_comparator writes 0..TOP and rejects anything above without touching the output") {
  sgfake::reset();
  PwmHandle pwm = nullptr;
  REQUIRE(pwm_create(bench_config(BridgeMode::in1_in2), &pwm) == ESP_OK);
  sg::PwmOutput& out = pwm_output(pwm);
  auto& w = sgfake::world();
  auto* left = w.cmprs[0].get();
  auto* right = w.cmprs[1].get();
  const size_t left_writes = left->history.size();

  CHECK(out.set_comparator(sg::Side::left, 0) == sg::Status::ok);
  CHECK(out.set_comparator(sg::Side::left, 1234) == sg::Status::ok);
  CHECK(out.set_comparator(sg::Side::right, sg::proto::kTop) == sg::Status::ok);
  CHECK(left->value == 1234);
  CHECK(right->value == sg::proto::kTop);

  const size_t calls = w.calls.size();
  CHECK(out.set_comparator(sg::Side::left, sg::proto::kTop + 1) == sg::Status::bad_field);
  CHECK(out.set_comparator(sg::Side::right, 0xFFFF) == sg::Status::bad_field);
  CHECK(out.set_comparator(static_cast<sg::Side>(2), 10) == sg::Status::bad_field);
  CHECK(w.calls.size() == calls);  // nothing reached the driver
  CHECK(left->value == 1234);
  CHECK(right->value == sg::proto::kTop);
  CHECK(left->history.size() == left_writes + 2);

  sgfake::fail_next("mcpwm_comparator_set_compare_value", ESP_FAIL);
  CHECK(out.set_comparator(sg::Side::left, 5) == sg::Status::io_error);
  CHECK(pwm_delete(pwm) == ESP_OK);
}

TEST_CASE("pwm: PWM+DIR bridges get one generator per leg and a direction level") {
  sgfake::reset();
  PwmHandle pwm = nullptr;
  REQUIRE(pwm_create(bench_config(BridgeMode::pwm_dir), &pwm) == ESP_OK);
  auto& w = sgfake::world();
  CHECK(w.gens.size() == 2);
  CHECK(generator_on(25) != nullptr);
  CHECK(generator_on(32) != nullptr);
  CHECK(w.gpio_level[26] == 0);  // left DIR forward
  CHECK(w.gpio_level[33] == 1);  // right DIR reversed
  CHECK(sgfake::count_calls("mcpwm_generator_set_force_level") == 0);
  CHECK(pwm_delete(pwm) == ESP_OK);
}

TEST_CASE("pwm: a failure half-way releases everything and returns the error") {
  for (const char* fn : {"mcpwm_new_generator", "mcpwm_new_comparator", "mcpwm_timer_start_stop"}) {
    sgfake::reset();
    sgfake::fail_next(fn, ESP_ERR_NOT_FOUND);
    PwmHandle pwm = nullptr;
    INFO("failing ", fn);
    CHECK(pwm_create(bench_config(BridgeMode::in1_in2), &pwm) == ESP_ERR_NOT_FOUND);
    CHECK(pwm == nullptr);
    auto& w = sgfake::world();
    for (auto& t : w.timers) CHECK((t->deleted && !t->enabled));
    for (auto& o : w.opers) CHECK(o->deleted);
    for (auto& c : w.cmprs) CHECK(c->deleted);
    for (auto& g : w.gens) CHECK(g->deleted);
    CHECK(w.gpio_level.count(23) == 0);  // bridge never enabled
  }
}

TEST_CASE("pwm: bad configurations are refused before touching the hardware") {
  sgfake::reset();
  PwmHandle pwm = nullptr;
  PwmConfig c = bench_config(BridgeMode::in1_in2);
  c.left.in2_gpio = -1;  // IN1/IN2 needs both pins
  CHECK(pwm_create(c, &pwm) == ESP_ERR_INVALID_ARG);
  c = bench_config(BridgeMode::in1_in2);
  c.period_ticks = 0;
  CHECK(pwm_create(c, &pwm) == ESP_ERR_INVALID_ARG);
  CHECK(sgfake::world().calls.empty());
}
