// Recording fake of the ESP-IDF functions the glue calls, compiled against the
// real ESP-IDF headers: each fake is a definition of the real declaration
// (extern "C", same signature), so a glue call that does not fit the real API
// fails to compile here as it would on the chip. Tests drive the fake (deliver
// radio frames, fire timers, turn encoder shafts, cut the power during NVS
// writes) and inspect what the glue asked the hardware to do and what it
// logged. Test-only: it uses the standard library freely and keeps its state
// in one global World.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "driver/gpio.h"
#include "driver/i2c_master.h"
#include "driver/mcpwm_prelude.h"
#include "driver/pulse_cnt.h"
#include "driver/uart.h"
#include "esp_log.h"
#include "esp_now.h"
#include "esp_task_wdt.h"
#include "esp_timer.h"
#include "nvs.h"
#include "soc/soc_caps.h"

namespace sgfake {

struct Timer {
  mcpwm_timer_config_t cfg{};
  bool enabled = false;
  bool running = false;
  bool deleted = false;
};
struct Oper {
  mcpwm_operator_config_t cfg{};
  Timer* timer = nullptr;
  bool deleted = false;
};
struct Cmpr {
  Oper* oper = nullptr;
  mcpwm_comparator_config_t cfg{};
  uint32_t value = 0;
  std::vector<uint32_t> history;
  bool deleted = false;
};
struct Gen {
  Oper* oper = nullptr;
  mcpwm_generator_config_t cfg{};
  std::vector<mcpwm_gen_timer_event_action_t> timer_actions;
  std::vector<mcpwm_gen_compare_event_action_t> compare_actions;
  int force_level = -1;
  bool force_hold = false;
  bool deleted = false;
};

struct PcntChannel {
  pcnt_chan_config_t cfg{};
  pcnt_channel_edge_action_t pos = PCNT_CHANNEL_EDGE_ACTION_HOLD, neg = PCNT_CHANNEL_EDGE_ACTION_HOLD;
  pcnt_channel_level_action_t high = PCNT_CHANNEL_LEVEL_ACTION_KEEP, low = PCNT_CHANNEL_LEVEL_ACTION_KEEP;
};
struct PcntUnit {
  pcnt_unit_config_t cfg{};
  uint32_t glitch_ns = 0;
  std::vector<PcntChannel*> channels;
  std::vector<int> watch_points;
  bool enabled = false;
  bool running = false;
  bool deleted = false;
  int hw_count = 0;   // the 16-bit hardware counter
  int accum = 0;      // the driver's accumulator (int, wraps like the real one)
  pcnt_watch_cb_t on_reach = nullptr;
  void* user = nullptr;
  int overflow_events = 0;
};

struct I2cBus {
  i2c_master_bus_config_t cfg{};
  bool deleted = false;
};
struct I2cDev {
  I2cBus* bus = nullptr;
  i2c_device_config_t cfg{};
  uint8_t regs[256] = {};
  esp_err_t fail = ESP_OK;
  int last_timeout_ms = 0;
  bool deleted = false;
};

struct EspTimer {
  esp_timer_create_args_t args{};
  uint64_t period_us = 0;
  bool active = false;
  bool periodic = false;
  bool deleted = false;
};

struct Task {
  void (*fn)(void*) = nullptr;
  void* arg = nullptr;
  std::string name;
  uint32_t stack = 0;
  unsigned prio = 0;
  int core = 0;
  uint32_t notifications = 0;
};

struct LogLine {
  esp_log_level_t level;
  std::string tag;
  std::string text;  // the formatted message, without ESP-IDF's level/time prefix
};

struct World {
  std::vector<std::string> calls;                  // every fake ESP-IDF function called, in order
  std::vector<LogLine> logs;                       // every ESP_LOGx line, in order
  std::map<std::string, std::vector<esp_err_t>> failures;  // queued results per function
  int64_t now_us = 0;

  std::vector<std::unique_ptr<Timer>> timers;
  std::vector<std::unique_ptr<Oper>> opers;
  std::vector<std::unique_ptr<Cmpr>> cmprs;
  std::vector<std::unique_ptr<Gen>> gens;
  std::map<int, int> gpio_level;
  std::map<int, gpio_pull_mode_t> gpio_pull;

  std::vector<std::unique_ptr<PcntUnit>> pcnt_units;
  std::vector<std::unique_ptr<PcntChannel>> pcnt_channels;

  std::vector<std::unique_ptr<I2cBus>> i2c_buses;
  std::vector<std::unique_ptr<I2cDev>> i2c_devs;

  // ESP-NOW
  bool espnow_init = false;
  esp_now_recv_cb_t recv_cb = nullptr;
  esp_now_send_cb_t send_cb = nullptr;
  std::vector<esp_now_peer_info_t> peers;
  std::vector<esp_now_rate_config_t> peer_rates;   // esp_now_set_peer_rate_config, in order (one per call)
  std::vector<std::vector<uint8_t>> sent;          // frames given to esp_now_send
  int in_wifi_callback = 0;                        // > 0 while a callback runs
  int sends_from_callback = 0;                     // esp_now_send calls made inside a callback
  uint8_t wifi_channel = 0;

  // esp_timer and FreeRTOS
  std::vector<std::unique_ptr<EspTimer>> esp_timers;
  std::vector<std::unique_ptr<Task>> tasks;
  Task main_task;
  Task* current_task = &main_task;

  // task watchdog: ESP-IDF starts it at boot (CONFIG_ESP_TASK_WDT_INIT=y)
  bool twdt_initialized = true;
  esp_task_wdt_config_t twdt{};
  std::vector<TaskHandle_t> twdt_tasks;
  int twdt_resets = 0;

  // NVS
  std::map<std::string, std::vector<uint8_t>> nvs;  // namespace/key -> blob
  std::string nvs_namespace;
  long write_budget = -1;   // bytes (and commits) until the power fails; -1 = never
  bool powered = true;

  // UART / USB-Serial/JTAG
  std::map<int, bool> uart_installed;
  std::vector<uint8_t> serial_rx;   // bytes the host sent
  std::vector<uint8_t> serial_tx;   // bytes the device wrote
  size_t uart_tx_free = 4096;
  int uart_baud = 0;
  int usb_installed = 0;
  size_t usb_accept = SIZE_MAX;     // bytes the USB FIFO takes per write
};

World& world();
void reset();
/// Records a call of fn and returns the failure queued for it, else ESP_OK.
esp_err_t enter(const char* fn);
/// Index of the first log line whose tag is tag and whose text contains every
/// one of the given fragments, or -1.
long find_log(const std::string& tag, const std::vector<std::string>& fragments);
/// The next call of fn returns err (queue several for several calls).
void fail_next(const std::string& fn, esp_err_t err);
/// Index of the first call named fn at or after from, or -1.
long find_call(const std::string& fn, size_t from = 0);
size_t count_calls(const std::string& fn);
/// True only if both were called and the first call of `first` came before
/// the first call of `then` (a plain index comparison would pass when `first`
/// was never called, as find_call gives -1).
bool called_before(const std::string& first, const std::string& then);

/// Turns a PCNT unit's shaft by n counts (sign = direction), one count at a
/// time, with the hardware's limit reset and the driver's accumulation.
void pcnt_turn(pcnt_unit_handle_t unit, long n);
PcntUnit* pcnt(size_t index);

/// Wi-Fi task: a frame arrives / the last send completes.
void espnow_deliver(const std::vector<uint8_t>& frame);
void espnow_complete_send(esp_now_send_status_t status);

/// Fires an esp_timer callback as the esp_timer task would.
void fire_esp_timer(size_t index);

// ---- for the fake's own definitions (fake_idf.cpp, fake_idf_system.cpp)

/// A fake's handle is a pointer to its state object.
template <class T, class H>
T* as(H handle) {
  return reinterpret_cast<T*>(handle);
}

}  // namespace sgfake

/// First line of a fake returning esp_err_t: record the call and return the
/// failure a test queued for it, if any.
#define SG_ENTER()                                       \
  do {                                                   \
    const esp_err_t sg_rc_ = ::sgfake::enter(__func__);  \
    if (sg_rc_ != ESP_OK) return sg_rc_;                 \
  } while (0)
