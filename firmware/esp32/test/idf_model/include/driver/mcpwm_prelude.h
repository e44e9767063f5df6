// Model of driver/mcpwm_prelude.h (esp_driver_mcpwm, ESP-IDF 5.5): timer, operator,
// comparator and generator, restricted to what also exists in ESP-IDF 6.0
// (no variadic action setters, no generator pull/open-drain/loop-back flags).
#pragma once
#include <stdbool.h>
#include <stdint.h>
#include "esp_err.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mcpwm_timer_t* mcpwm_timer_handle_t;
typedef struct mcpwm_oper_t* mcpwm_oper_handle_t;
typedef struct mcpwm_cmpr_t* mcpwm_cmpr_handle_t;
typedef struct mcpwm_gen_t* mcpwm_gen_handle_t;

typedef enum { MCPWM_TIMER_CLK_SRC_PLL160M = 8, MCPWM_TIMER_CLK_SRC_DEFAULT = 8 } mcpwm_timer_clock_source_t;

typedef enum {
  MCPWM_TIMER_COUNT_MODE_PAUSE,
  MCPWM_TIMER_COUNT_MODE_UP,
  MCPWM_TIMER_COUNT_MODE_DOWN,
  MCPWM_TIMER_COUNT_MODE_UP_DOWN,
} mcpwm_timer_count_mode_t;

typedef enum {
  MCPWM_TIMER_DIRECTION_UP,
  MCPWM_TIMER_DIRECTION_DOWN,
} mcpwm_timer_direction_t;

typedef enum {
  MCPWM_TIMER_EVENT_EMPTY,
  MCPWM_TIMER_EVENT_FULL,
  MCPWM_TIMER_EVENT_INVALID,
} mcpwm_timer_event_t;

typedef enum {
  MCPWM_GEN_ACTION_KEEP,
  MCPWM_GEN_ACTION_LOW,
  MCPWM_GEN_ACTION_HIGH,
  MCPWM_GEN_ACTION_TOGGLE,
} mcpwm_generator_action_t;

typedef enum {
  MCPWM_TIMER_STOP_EMPTY,
  MCPWM_TIMER_STOP_FULL,
  MCPWM_TIMER_START_NO_STOP,
  MCPWM_TIMER_START_STOP_EMPTY,
  MCPWM_TIMER_START_STOP_FULL,
} mcpwm_timer_start_stop_cmd_t;

typedef struct {
  int group_id;
  mcpwm_timer_clock_source_t clk_src;
  uint32_t resolution_hz;
  mcpwm_timer_count_mode_t count_mode;
  uint32_t period_ticks;
  int intr_priority;
  struct extra_mcpwm_timer_flags {
    uint32_t update_period_on_empty : 1;
    uint32_t update_period_on_sync : 1;
    uint32_t allow_pd : 1;
  } flags;
} mcpwm_timer_config_t;

esp_err_t mcpwm_new_timer(const mcpwm_timer_config_t* config, mcpwm_timer_handle_t* ret_timer);
esp_err_t mcpwm_del_timer(mcpwm_timer_handle_t timer);
esp_err_t mcpwm_timer_enable(mcpwm_timer_handle_t timer);
esp_err_t mcpwm_timer_disable(mcpwm_timer_handle_t timer);
esp_err_t mcpwm_timer_start_stop(mcpwm_timer_handle_t timer, mcpwm_timer_start_stop_cmd_t command);

typedef struct {
  int group_id;
  int intr_priority;
  struct extra_mcpwm_operator_flags {
    uint32_t update_gen_action_on_tez : 1;
    uint32_t update_gen_action_on_tep : 1;
    uint32_t update_gen_action_on_sync : 1;
    uint32_t update_dead_time_on_tez : 1;
    uint32_t update_dead_time_on_tep : 1;
    uint32_t update_dead_time_on_sync : 1;
  } flags;
} mcpwm_operator_config_t;

esp_err_t mcpwm_new_operator(const mcpwm_operator_config_t* config, mcpwm_oper_handle_t* ret_oper);
esp_err_t mcpwm_del_operator(mcpwm_oper_handle_t oper);
esp_err_t mcpwm_operator_connect_timer(mcpwm_oper_handle_t oper, mcpwm_timer_handle_t timer);

typedef struct {
  int intr_priority;
  struct extra_mcpwm_comparator_flags {
    uint32_t update_cmp_on_tez : 1;
    uint32_t update_cmp_on_tep : 1;
    uint32_t update_cmp_on_sync : 1;
  } flags;
} mcpwm_comparator_config_t;

esp_err_t mcpwm_new_comparator(mcpwm_oper_handle_t oper, const mcpwm_comparator_config_t* config,
                               mcpwm_cmpr_handle_t* ret_cmpr);
esp_err_t mcpwm_del_comparator(mcpwm_cmpr_handle_t cmpr);
esp_err_t mcpwm_comparator_set_compare_value(mcpwm_cmpr_handle_t cmpr, uint32_t cmp_ticks);

typedef struct {
  int gen_gpio_num;
  struct {
    uint32_t invert_pwm : 1;
  } flags;
} mcpwm_generator_config_t;

esp_err_t mcpwm_new_generator(mcpwm_oper_handle_t oper, const mcpwm_generator_config_t* config,
                              mcpwm_gen_handle_t* ret_gen);
esp_err_t mcpwm_del_generator(mcpwm_gen_handle_t gen);
esp_err_t mcpwm_generator_set_force_level(mcpwm_gen_handle_t gen, int level, bool hold_on);

typedef struct {
  mcpwm_timer_direction_t direction;
  mcpwm_timer_event_t event;
  mcpwm_generator_action_t action;
} mcpwm_gen_timer_event_action_t;

typedef struct {
  mcpwm_timer_direction_t direction;
  mcpwm_cmpr_handle_t comparator;
  mcpwm_generator_action_t action;
} mcpwm_gen_compare_event_action_t;

// Like ESP-IDF, the helpers build compound literals (a GNU extension in C++).
#define MCPWM_GEN_TIMER_EVENT_ACTION(dir, ev, act) \
  (mcpwm_gen_timer_event_action_t) { .direction = dir, .event = ev, .action = act }
#define MCPWM_GEN_COMPARE_EVENT_ACTION(dir, cmp, act) \
  (mcpwm_gen_compare_event_action_t) { .direction = dir, .comparator = cmp, .action = act }

esp_err_t mcpwm_generator_set_action_on_timer_event(mcpwm_gen_handle_t gen,
                                                    mcpwm_gen_timer_event_action_t ev_act);
esp_err_t mcpwm_generator_set_action_on_compare_event(mcpwm_gen_handle_t generator,
                                                      mcpwm_gen_compare_event_action_t ev_act);

#ifdef __cplusplus
}
#endif
