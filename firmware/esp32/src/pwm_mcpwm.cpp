#include "sg_esp/pwm_mcpwm.hpp"

#include <new>

#include "driver/gpio.h"
#include "driver/mcpwm_prelude.h"
#include "sg_esp/esp_status.hpp"

namespace sg::esp {
namespace {

const char* const kTag = "sg_pwm";

// One leg = one operator, one comparator and one or two generators.
struct Leg {
  mcpwm_oper_handle_t oper = nullptr;
  mcpwm_cmpr_handle_t cmpr = nullptr;
  mcpwm_gen_handle_t gen_pwm = nullptr;    // IN1 or PWM
  mcpwm_gen_handle_t gen_other = nullptr;  // IN2 (in1_in2 mode only)
};

}  // namespace

struct McpwmPwm final : PwmOutput {
  PwmConfig config{};
  mcpwm_timer_handle_t timer = nullptr;
  Leg legs[2]{};
  bool running = false;

  Status set_comparator(Side side, uint16_t cmp) override {
    const auto index = static_cast<unsigned>(side);
    // The hal contract rejects out-of-range values instead of clamping, so a
    // bug upstream shows as an error rather than a silently saturated leg.
    // The driver would reject cmp > period too, but only after logging.
    if (index > 1 || cmp > config.period_ticks || legs[index].cmpr == nullptr) return Status::bad_field;
    return to_status(SG_ESP_CHECKED(kTag, mcpwm_comparator_set_compare_value(legs[index].cmpr, cmp)));
  }
};

namespace {

esp_err_t connect_generator(mcpwm_oper_handle_t oper, mcpwm_cmpr_handle_t cmpr, int gpio,
                            mcpwm_gen_handle_t* ret) {
  mcpwm_generator_config_t gen_config = {};
  gen_config.gen_gpio_num = gpio;  // only portable fields: no pull/OD flags (gone in 6.0)
  SG_ESP_RETURN_ON_ERROR(kTag, mcpwm_new_generator(oper, &gen_config, ret));
  // Singular setters only: the variadic ones were removed in ESP-IDF 6.0.
  SG_ESP_RETURN_ON_ERROR(kTag, mcpwm_generator_set_action_on_timer_event(
                                   *ret, MCPWM_GEN_TIMER_EVENT_ACTION(MCPWM_TIMER_DIRECTION_UP, MCPWM_TIMER_EVENT_EMPTY,
                                                                      MCPWM_GEN_ACTION_HIGH)));
  return SG_ESP_CHECKED(kTag, mcpwm_generator_set_action_on_compare_event(
                                  *ret, MCPWM_GEN_COMPARE_EVENT_ACTION(MCPWM_TIMER_DIRECTION_UP, cmpr,
                                                                       MCPWM_GEN_ACTION_LOW)));
}

esp_err_t configure_output_gpio(int gpio, uint32_t level) {
  gpio_config_t io = {};
  io.pin_bit_mask = 1ULL << gpio;
  io.mode = GPIO_MODE_OUTPUT;
  io.pull_up_en = GPIO_PULLUP_DISABLE;
  io.pull_down_en = GPIO_PULLDOWN_DISABLE;
  io.intr_type = GPIO_INTR_DISABLE;
  SG_ESP_RETURN_ON_ERROR(kTag, gpio_config(&io));
  return SG_ESP_CHECKED(kTag, gpio_set_level(static_cast<gpio_num_t>(gpio), level));
}

// One leg, in the order the MCPWM driver requires: operator, connected to the
// timer before any comparator or generator action, then comparator, generators,
// actions and a 0 % start value.
esp_err_t build_leg(McpwmPwm& pwm, const PwmLegPins& pins, Leg& leg) {
  mcpwm_operator_config_t oper_config = {};
  oper_config.group_id = pwm.config.group_id;  // must be the timer's group
  SG_ESP_RETURN_ON_ERROR(kTag, mcpwm_new_operator(&oper_config, &leg.oper));
  SG_ESP_RETURN_ON_ERROR(kTag, mcpwm_operator_connect_timer(leg.oper, pwm.timer));

  mcpwm_comparator_config_t cmpr_config = {};
  cmpr_config.flags.update_cmp_on_tez = true;  // a new value never cuts a period short
  SG_ESP_RETURN_ON_ERROR(kTag, mcpwm_new_comparator(leg.oper, &cmpr_config, &leg.cmpr));

  // Direction is fixed per leg; the core only ever changes the duty.
  const bool in1_in2 = pwm.config.mode == BridgeMode::in1_in2;
  const int pwm_gpio = (in1_in2 && pins.reverse) ? pins.in2_gpio : pins.in1_gpio;
  esp_err_t err = connect_generator(leg.oper, leg.cmpr, pwm_gpio, &leg.gen_pwm);
  if (err != ESP_OK) return err;
  if (in1_in2) {
    const int other_gpio = pins.reverse ? pins.in1_gpio : pins.in2_gpio;
    err = connect_generator(leg.oper, leg.cmpr, other_gpio, &leg.gen_other);
    if (err != ESP_OK) return err;
  }
  SG_ESP_RETURN_ON_ERROR(kTag, mcpwm_comparator_set_compare_value(leg.cmpr, 0));

  if (in1_in2) {
    // bdc-style drive/coast: PWM on the driving input, the other held LOW.
    SG_ESP_RETURN_ON_ERROR(kTag, mcpwm_generator_set_force_level(leg.gen_pwm, -1, true));
    return SG_ESP_CHECKED(kTag, mcpwm_generator_set_force_level(leg.gen_other, 0, true));
  }
  if (pins.in2_gpio >= 0) return configure_output_gpio(pins.in2_gpio, pins.reverse ? 1u : 0u);
  return ESP_OK;
}

void release(McpwmPwm& pwm) {
  if (pwm.running) {
    (void)SG_ESP_CHECKED(kTag, mcpwm_timer_start_stop(pwm.timer, MCPWM_TIMER_STOP_EMPTY));
    (void)SG_ESP_CHECKED(kTag, mcpwm_timer_disable(pwm.timer));
    pwm.running = false;
  }
  // Tear-down goes on past a failure (logged) so every handle is released.
  for (Leg& leg : pwm.legs) {
    if (leg.gen_other != nullptr) (void)SG_ESP_CHECKED(kTag, mcpwm_del_generator(leg.gen_other));
    if (leg.gen_pwm != nullptr) (void)SG_ESP_CHECKED(kTag, mcpwm_del_generator(leg.gen_pwm));
    if (leg.cmpr != nullptr) (void)SG_ESP_CHECKED(kTag, mcpwm_del_comparator(leg.cmpr));
    if (leg.oper != nullptr) (void)SG_ESP_CHECKED(kTag, mcpwm_del_operator(leg.oper));
    leg = Leg{};
  }
  if (pwm.timer != nullptr) (void)SG_ESP_CHECKED(kTag, mcpwm_del_timer(pwm.timer));
  pwm.timer = nullptr;
}

bool pins_valid(const PwmConfig& c, const PwmLegPins& pins) {
  if (pins.in1_gpio < 0) return false;
  return c.mode == BridgeMode::pwm_dir || pins.in2_gpio >= 0;
}

esp_err_t build(McpwmPwm& pwm) {
  mcpwm_timer_config_t timer_config = {};
  timer_config.group_id = pwm.config.group_id;
  timer_config.clk_src = MCPWM_TIMER_CLK_SRC_DEFAULT;
  timer_config.resolution_hz = pwm.config.resolution_hz;
  timer_config.count_mode = MCPWM_TIMER_COUNT_MODE_UP;
  timer_config.period_ticks = pwm.config.period_ticks;
  SG_ESP_RETURN_ON_ERROR(kTag, mcpwm_new_timer(&timer_config, &pwm.timer));

  esp_err_t err = build_leg(pwm, pwm.config.left, pwm.legs[0]);
  if (err != ESP_OK) return err;
  err = build_leg(pwm, pwm.config.right, pwm.legs[1]);
  if (err != ESP_OK) return err;

  SG_ESP_RETURN_ON_ERROR(kTag, mcpwm_timer_enable(pwm.timer));
  err = SG_ESP_CHECKED(kTag, mcpwm_timer_start_stop(pwm.timer, MCPWM_TIMER_START_NO_STOP));
  if (err != ESP_OK) {
    (void)SG_ESP_CHECKED(kTag, mcpwm_timer_disable(pwm.timer));
    return err;
  }
  pwm.running = true;
  // Outputs are at 0 % now, so the bridge may wake up.
  if (pwm.config.enable_gpio >= 0) return configure_output_gpio(pwm.config.enable_gpio, 1);
  return ESP_OK;
}

}  // namespace

esp_err_t pwm_create(const PwmConfig& config, PwmHandle* ret) {
  if (ret == nullptr || config.resolution_hz == 0 || config.period_ticks == 0 ||
      config.period_ticks > 0xFFFF || !pins_valid(config, config.left) || !pins_valid(config, config.right)) {
    return ESP_ERR_INVALID_ARG;
  }
  auto* pwm = new (std::nothrow) McpwmPwm();
  if (pwm == nullptr) return ESP_ERR_NO_MEM;
  pwm->config = config;
  const esp_err_t err = build(*pwm);
  if (err != ESP_OK) {
    release(*pwm);
    delete pwm;
    return err;
  }
  *ret = pwm;
  return ESP_OK;
}

esp_err_t pwm_delete(PwmHandle pwm) {
  if (pwm == nullptr) return ESP_ERR_INVALID_ARG;
  if (pwm->config.enable_gpio >= 0) {
    (void)SG_ESP_CHECKED(kTag, gpio_set_level(static_cast<gpio_num_t>(pwm->config.enable_gpio), 0));
  }
  release(*pwm);
  delete pwm;
  return ESP_OK;
}

PwmOutput& pwm_output(PwmHandle pwm) { return *pwm; }

}  // namespace sg::esp
