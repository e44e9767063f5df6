// The recording fake's world and its peripheral drivers (GPIO, MCPWM, PCNT,
// I2C); system services are in fake_idf_system.cpp. Every fake records its
// name, then returns a queued failure if the test asked for one, else behaves
// like a well-wired board.
#include "fake_idf.hpp"

#include <cstring>

namespace sgfake {
namespace {
World* g_world = new World();
}

World& world() { return *g_world; }

void reset() {
  delete g_world;
  g_world = new World();
}

void fail_next(const std::string& fn, esp_err_t err) { world().failures[fn].push_back(err); }

esp_err_t enter(const char* fn) {
  auto& w = world();
  w.calls.emplace_back(fn);
  auto it = w.failures.find(fn);
  if (it == w.failures.end() || it->second.empty()) return ESP_OK;
  const esp_err_t err = it->second.front();
  it->second.erase(it->second.begin());
  return err;
}

long find_log(const std::string& tag, const std::vector<std::string>& fragments) {
  const auto& logs = world().logs;
  for (size_t i = 0; i < logs.size(); ++i) {
    if (logs[i].tag != tag) continue;
    bool all = true;
    for (const auto& f : fragments) all = all && logs[i].text.find(f) != std::string::npos;
    if (all) return static_cast<long>(i);
  }
  return -1;
}

long find_call(const std::string& fn, size_t from) {
  const auto& calls = world().calls;
  for (size_t i = from; i < calls.size(); ++i)
    if (calls[i] == fn) return static_cast<long>(i);
  return -1;
}

bool called_before(const std::string& first, const std::string& then) {
  const long a = find_call(first);
  const long b = find_call(then);
  return a >= 0 && b >= 0 && a < b;
}

size_t count_calls(const std::string& fn) {
  size_t n = 0;
  for (const auto& c : world().calls) n += c == fn ? 1 : 0;
  return n;
}

PcntUnit* pcnt(size_t index) { return world().pcnt_units.at(index).get(); }

void pcnt_turn(pcnt_unit_handle_t handle, long n) {
  auto* unit = reinterpret_cast<PcntUnit*>(handle);
  const int step = n >= 0 ? 1 : -1;
  for (long i = 0; i != n; i += step) {
    unit->hw_count += step;
    const bool at_high = unit->hw_count == unit->cfg.high_limit;
    const bool at_low = unit->hw_count == unit->cfg.low_limit;
    if (!at_high && !at_low) continue;
    // The hardware resets to 0 at a limit; the driver's ISR adds the limit
    // to its accumulator when accum_count is set and a watch point is there.
    const int limit = unit->hw_count;
    bool watched = false;
    for (int w : unit->watch_points) watched = watched || w == limit;
    unit->hw_count = 0;
    ++unit->overflow_events;
    if (unit->cfg.flags.accum_count && watched) {
      unit->accum = static_cast<int>(static_cast<unsigned>(unit->accum) + static_cast<unsigned>(limit));
    }
    if (watched && unit->on_reach != nullptr) {
      pcnt_watch_event_data_t ev{};
      ev.watch_point_value = limit;
      (void)unit->on_reach(handle, &ev, unit->user);
    }
  }
}

void espnow_deliver(const std::vector<uint8_t>& frame) {
  World& w = world();
  if (w.recv_cb == nullptr) return;
  uint8_t src[6] = {1, 2, 3, 4, 5, 6};
  uint8_t dst[6] = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  wifi_pkt_rx_ctrl_t ctrl{};
  esp_now_recv_info_t info{src, dst, &ctrl};
  ++w.in_wifi_callback;
  w.recv_cb(&info, frame.data(), static_cast<int>(frame.size()));
  --w.in_wifi_callback;
}

void espnow_complete_send(esp_now_send_status_t status) {
  World& w = world();
  if (w.send_cb == nullptr) return;
  ++w.in_wifi_callback;
#if ESP_IDF_VERSION >= ESP_IDF_VERSION_VAL(5, 5, 0)
  uint8_t dst[6] = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  wifi_tx_info_t info{};
  info.des_addr = dst;
  info.tx_status = status == ESP_NOW_SEND_SUCCESS ? WIFI_SEND_SUCCESS : WIFI_SEND_FAIL;
  w.send_cb(&info, status);
#else
  uint8_t dst[6] = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};
  w.send_cb(dst, status);
#endif
  --w.in_wifi_callback;
}

void fire_esp_timer(size_t index) {
  EspTimer* t = world().esp_timers.at(index).get();
  if (!t->active) return;
  if (!t->periodic) t->active = false;
  t->args.callback(t->args.arg);
}

}  // namespace sgfake

using sgfake::as;
using sgfake::world;

extern "C" {

// ---------------------------------------------------------------- GPIO
esp_err_t gpio_config(const gpio_config_t* cfg) {
  SG_ENTER();
  for (int pin = 0; pin < 64; ++pin)
    if (cfg->pin_bit_mask & (1ULL << pin)) world().gpio_level[pin] = 0;
  return ESP_OK;
}
esp_err_t gpio_set_level(gpio_num_t gpio_num, uint32_t level) {
  SG_ENTER();
  world().gpio_level[gpio_num] = static_cast<int>(level);
  return ESP_OK;
}
esp_err_t gpio_set_pull_mode(gpio_num_t gpio_num, gpio_pull_mode_t pull) {
  SG_ENTER();
  world().gpio_pull[gpio_num] = pull;
  return ESP_OK;
}

// ---------------------------------------------------------------- MCPWM
esp_err_t mcpwm_new_timer(const mcpwm_timer_config_t* config, mcpwm_timer_handle_t* ret) {
  SG_ENTER();
  auto t = std::make_unique<sgfake::Timer>();
  t->cfg = *config;
  *ret = reinterpret_cast<mcpwm_timer_handle_t>(t.get());
  world().timers.push_back(std::move(t));
  return ESP_OK;
}
esp_err_t mcpwm_del_timer(mcpwm_timer_handle_t timer) {
  SG_ENTER();
  if (as<sgfake::Timer>(timer)->enabled) return ESP_ERR_INVALID_STATE;
  as<sgfake::Timer>(timer)->deleted = true;
  return ESP_OK;
}
esp_err_t mcpwm_timer_enable(mcpwm_timer_handle_t timer) {
  SG_ENTER();
  as<sgfake::Timer>(timer)->enabled = true;
  return ESP_OK;
}
esp_err_t mcpwm_timer_disable(mcpwm_timer_handle_t timer) {
  SG_ENTER();
  as<sgfake::Timer>(timer)->enabled = false;
  return ESP_OK;
}
esp_err_t mcpwm_timer_start_stop(mcpwm_timer_handle_t timer, mcpwm_timer_start_stop_cmd_t command) {
  SG_ENTER();
  auto* t = as<sgfake::Timer>(timer);
  if (!t->enabled) return ESP_ERR_INVALID_STATE;
  t->running = command == MCPWM_TIMER_START_NO_STOP;
  return ESP_OK;
}
esp_err_t mcpwm_new_operator(const mcpwm_operator_config_t* config, mcpwm_oper_handle_t* ret) {
  SG_ENTER();
  auto o = std::make_unique<sgfake::Oper>();
  o->cfg = *config;
  *ret = reinterpret_cast<mcpwm_oper_handle_t>(o.get());
  world().opers.push_back(std::move(o));
  return ESP_OK;
}
esp_err_t mcpwm_del_operator(mcpwm_oper_handle_t oper) {
  SG_ENTER();
  as<sgfake::Oper>(oper)->deleted = true;
  return ESP_OK;
}
esp_err_t mcpwm_operator_connect_timer(mcpwm_oper_handle_t oper, mcpwm_timer_handle_t timer) {
  SG_ENTER();
  auto* o = as<sgfake::Oper>(oper);
  auto* t = as<sgfake::Timer>(timer);
  if (o->cfg.group_id != t->cfg.group_id) return ESP_ERR_INVALID_ARG;
  o->timer = t;
  return ESP_OK;
}
esp_err_t mcpwm_new_comparator(mcpwm_oper_handle_t oper, const mcpwm_comparator_config_t* config,
                               mcpwm_cmpr_handle_t* ret) {
  SG_ENTER();
  auto c = std::make_unique<sgfake::Cmpr>();
  c->oper = as<sgfake::Oper>(oper);
  c->cfg = *config;
  *ret = reinterpret_cast<mcpwm_cmpr_handle_t>(c.get());
  world().cmprs.push_back(std::move(c));
  return ESP_OK;
}
esp_err_t mcpwm_del_comparator(mcpwm_cmpr_handle_t cmpr) {
  SG_ENTER();
  as<sgfake::Cmpr>(cmpr)->deleted = true;
  return ESP_OK;
}
esp_err_t mcpwm_comparator_set_compare_value(mcpwm_cmpr_handle_t cmpr, uint32_t cmp_ticks) {
  SG_ENTER();
  auto* c = as<sgfake::Cmpr>(cmpr);
  // As in the driver: needs a connected timer and cmp <= peak.
  if (c->oper->timer == nullptr) return ESP_ERR_INVALID_STATE;
  if (cmp_ticks > c->oper->timer->cfg.period_ticks) return ESP_ERR_INVALID_ARG;
  c->value = cmp_ticks;
  c->history.push_back(cmp_ticks);
  return ESP_OK;
}
esp_err_t mcpwm_new_generator(mcpwm_oper_handle_t oper, const mcpwm_generator_config_t* config,
                              mcpwm_gen_handle_t* ret) {
  SG_ENTER();
  auto g = std::make_unique<sgfake::Gen>();
  g->oper = as<sgfake::Oper>(oper);
  g->cfg = *config;
  *ret = reinterpret_cast<mcpwm_gen_handle_t>(g.get());
  world().gens.push_back(std::move(g));
  return ESP_OK;
}
esp_err_t mcpwm_del_generator(mcpwm_gen_handle_t gen) {
  SG_ENTER();
  as<sgfake::Gen>(gen)->deleted = true;
  return ESP_OK;
}
esp_err_t mcpwm_generator_set_force_level(mcpwm_gen_handle_t gen, int level, bool hold_on) {
  SG_ENTER();
  if (level < -1 || level > 1) return ESP_ERR_INVALID_ARG;
  as<sgfake::Gen>(gen)->force_level = level;
  as<sgfake::Gen>(gen)->force_hold = hold_on;
  return ESP_OK;
}
esp_err_t mcpwm_generator_set_action_on_timer_event(mcpwm_gen_handle_t gen, mcpwm_gen_timer_event_action_t ev_act) {
  SG_ENTER();
  auto* g = as<sgfake::Gen>(gen);
  if (g->oper->timer == nullptr) return ESP_ERR_INVALID_STATE;
  g->timer_actions.push_back(ev_act);
  return ESP_OK;
}
esp_err_t mcpwm_generator_set_action_on_compare_event(mcpwm_gen_handle_t gen,
                                                      mcpwm_gen_compare_event_action_t ev_act) {
  SG_ENTER();
  auto* g = as<sgfake::Gen>(gen);
  if (g->oper->timer == nullptr) return ESP_ERR_INVALID_STATE;
  g->compare_actions.push_back(ev_act);
  return ESP_OK;
}

// ---------------------------------------------------------------- PCNT
esp_err_t pcnt_new_unit(const pcnt_unit_config_t* config, pcnt_unit_handle_t* ret) {
  SG_ENTER();
  if (config->low_limit >= 0 || config->high_limit <= 0 || config->low_limit < -32768 || config->high_limit > 32767)
    return ESP_ERR_INVALID_ARG;
  auto u = std::make_unique<sgfake::PcntUnit>();
  u->cfg = *config;
  *ret = reinterpret_cast<pcnt_unit_handle_t>(u.get());
  world().pcnt_units.push_back(std::move(u));
  return ESP_OK;
}
esp_err_t pcnt_del_unit(pcnt_unit_handle_t unit) {
  SG_ENTER();
  as<sgfake::PcntUnit>(unit)->deleted = true;
  return ESP_OK;
}
esp_err_t pcnt_unit_set_glitch_filter(pcnt_unit_handle_t unit, const pcnt_glitch_filter_config_t* config) {
  SG_ENTER();
  if (as<sgfake::PcntUnit>(unit)->enabled) return ESP_ERR_INVALID_STATE;
  if (config != nullptr && config->max_glitch_ns > 12787) return ESP_ERR_INVALID_ARG;  // 1023 APB cycles
  as<sgfake::PcntUnit>(unit)->glitch_ns = config ? config->max_glitch_ns : 0;
  return ESP_OK;
}
esp_err_t pcnt_unit_enable(pcnt_unit_handle_t unit) {
  SG_ENTER();
  as<sgfake::PcntUnit>(unit)->enabled = true;
  return ESP_OK;
}
esp_err_t pcnt_unit_disable(pcnt_unit_handle_t unit) {
  SG_ENTER();
  as<sgfake::PcntUnit>(unit)->enabled = false;
  return ESP_OK;
}
esp_err_t pcnt_unit_start(pcnt_unit_handle_t unit) {
  SG_ENTER();
  if (!as<sgfake::PcntUnit>(unit)->enabled) return ESP_ERR_INVALID_STATE;
  as<sgfake::PcntUnit>(unit)->running = true;
  return ESP_OK;
}
esp_err_t pcnt_unit_stop(pcnt_unit_handle_t unit) {
  SG_ENTER();
  as<sgfake::PcntUnit>(unit)->running = false;
  return ESP_OK;
}
esp_err_t pcnt_unit_clear_count(pcnt_unit_handle_t unit) {
  SG_ENTER();
  as<sgfake::PcntUnit>(unit)->hw_count = 0;
  as<sgfake::PcntUnit>(unit)->accum = 0;
  return ESP_OK;
}
esp_err_t pcnt_unit_get_count(pcnt_unit_handle_t unit, int* value) {
  SG_ENTER();
  auto* u = as<sgfake::PcntUnit>(unit);
  *value = static_cast<int>(static_cast<unsigned>(u->accum) + static_cast<unsigned>(u->hw_count));
  return ESP_OK;
}
esp_err_t pcnt_unit_register_event_callbacks(pcnt_unit_handle_t unit, const pcnt_event_callbacks_t* cbs,
                                             void* user_data) {
  SG_ENTER();
  if (as<sgfake::PcntUnit>(unit)->enabled) return ESP_ERR_INVALID_STATE;
  as<sgfake::PcntUnit>(unit)->on_reach = cbs->on_reach;
  as<sgfake::PcntUnit>(unit)->user = user_data;
  return ESP_OK;
}
esp_err_t pcnt_unit_add_watch_point(pcnt_unit_handle_t unit, int watch_point) {
  SG_ENTER();
  auto* u = as<sgfake::PcntUnit>(unit);
  if (watch_point > u->cfg.high_limit || watch_point < u->cfg.low_limit) return ESP_ERR_INVALID_ARG;
  for (int w : u->watch_points)
    if (w == watch_point) return ESP_ERR_INVALID_STATE;
  u->watch_points.push_back(watch_point);
  return ESP_OK;
}
esp_err_t pcnt_new_channel(pcnt_unit_handle_t unit, const pcnt_chan_config_t* config, pcnt_channel_handle_t* ret) {
  SG_ENTER();
  auto c = std::make_unique<sgfake::PcntChannel>();
  c->cfg = *config;
  as<sgfake::PcntUnit>(unit)->channels.push_back(c.get());
  *ret = reinterpret_cast<pcnt_channel_handle_t>(c.get());
  world().pcnt_channels.push_back(std::move(c));
  return ESP_OK;
}
esp_err_t pcnt_del_channel(pcnt_channel_handle_t chan) {
  SG_ENTER();
  (void)chan;
  return ESP_OK;
}
esp_err_t pcnt_channel_set_edge_action(pcnt_channel_handle_t chan, pcnt_channel_edge_action_t pos_act,
                                       pcnt_channel_edge_action_t neg_act) {
  SG_ENTER();
  as<sgfake::PcntChannel>(chan)->pos = pos_act;
  as<sgfake::PcntChannel>(chan)->neg = neg_act;
  return ESP_OK;
}
esp_err_t pcnt_channel_set_level_action(pcnt_channel_handle_t chan, pcnt_channel_level_action_t high_act,
                                        pcnt_channel_level_action_t low_act) {
  SG_ENTER();
  as<sgfake::PcntChannel>(chan)->high = high_act;
  as<sgfake::PcntChannel>(chan)->low = low_act;
  return ESP_OK;
}

// ---------------------------------------------------------------- I2C
esp_err_t i2c_new_master_bus(const i2c_master_bus_config_t* bus_config, i2c_master_bus_handle_t* ret) {
  SG_ENTER();
  auto b = std::make_unique<sgfake::I2cBus>();
  b->cfg = *bus_config;
  *ret = reinterpret_cast<i2c_master_bus_handle_t>(b.get());
  world().i2c_buses.push_back(std::move(b));
  return ESP_OK;
}
esp_err_t i2c_del_master_bus(i2c_master_bus_handle_t bus) {
  SG_ENTER();
  as<sgfake::I2cBus>(bus)->deleted = true;
  return ESP_OK;
}
esp_err_t i2c_master_bus_add_device(i2c_master_bus_handle_t bus, const i2c_device_config_t* dev_config,
                                    i2c_master_dev_handle_t* ret) {
  SG_ENTER();
  auto d = std::make_unique<sgfake::I2cDev>();
  d->bus = as<sgfake::I2cBus>(bus);
  d->cfg = *dev_config;
  *ret = reinterpret_cast<i2c_master_dev_handle_t>(d.get());
  world().i2c_devs.push_back(std::move(d));
  return ESP_OK;
}
esp_err_t i2c_master_bus_rm_device(i2c_master_dev_handle_t dev) {
  SG_ENTER();
  as<sgfake::I2cDev>(dev)->deleted = true;
  return ESP_OK;
}
esp_err_t i2c_master_transmit_receive(i2c_master_dev_handle_t i2c_dev, const uint8_t* write_buffer, size_t write_size,
                                      uint8_t* read_buffer, size_t read_size, int xfer_timeout_ms) {
  SG_ENTER();
  auto* d = as<sgfake::I2cDev>(i2c_dev);
  d->last_timeout_ms = xfer_timeout_ms;
  if (d->fail != ESP_OK) return d->fail;
  if (write_size != 1) return ESP_ERR_INVALID_ARG;
  // The AS5600 auto-increments the register address within a read.
  for (size_t i = 0; i < read_size; ++i) read_buffer[i] = d->regs[(write_buffer[0] + i) & 0xFF];
  return ESP_OK;
}

}  // extern "C"
