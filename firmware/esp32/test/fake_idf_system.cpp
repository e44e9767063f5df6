// The recording fake's system services: error names, logging, FreeRTOS, the
// host port layer (host_port/freertos/portmacro.h), esp_timer, the task
// watchdog, UART/USB-Serial/JTAG, NVS, Wi-Fi and ESP-NOW. Definitions of the
// real ESP-IDF declarations, as in fake_idf.cpp.
#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "fake_idf.hpp"
#include "soc/soc_caps.h"
#if SOC_USB_SERIAL_JTAG_SUPPORTED
#include "driver/usb_serial_jtag.h"
#endif
#include "esp_event.h"
#include "esp_heap_caps.h"
#include "esp_log.h"
#include "esp_netif.h"
#include "esp_system.h"
#include "esp_private/wifi_os_adapter.h"
#include "esp_wifi.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "nvs_flash.h"

using sgfake::as;
using sgfake::world;

namespace {

struct ErrName {
  esp_err_t code;
  const char* name;
};

// The codes the glue and its tests meet, under the names ESP-IDF prints.
#define SG_ERR_NAME(code) {code, #code}
const ErrName kErrNames[] = {
    SG_ERR_NAME(ESP_OK),
    SG_ERR_NAME(ESP_FAIL),
    SG_ERR_NAME(ESP_ERR_NO_MEM),
    SG_ERR_NAME(ESP_ERR_INVALID_ARG),
    SG_ERR_NAME(ESP_ERR_INVALID_STATE),
    SG_ERR_NAME(ESP_ERR_INVALID_SIZE),
    SG_ERR_NAME(ESP_ERR_NOT_FOUND),
    SG_ERR_NAME(ESP_ERR_NOT_SUPPORTED),
    SG_ERR_NAME(ESP_ERR_TIMEOUT),
    SG_ERR_NAME(ESP_ERR_NVS_NOT_FOUND),
    SG_ERR_NAME(ESP_ERR_NVS_NO_FREE_PAGES),
    SG_ERR_NAME(ESP_ERR_NVS_NEW_VERSION_FOUND),
    SG_ERR_NAME(ESP_ERR_NVS_INVALID_LENGTH),
    SG_ERR_NAME(ESP_ERR_ESPNOW_NOT_INIT),
    SG_ERR_NAME(ESP_ERR_ESPNOW_ARG),
    SG_ERR_NAME(ESP_ERR_ESPNOW_NO_MEM),
    SG_ERR_NAME(ESP_ERR_ESPNOW_NOT_FOUND),
    SG_ERR_NAME(ESP_ERR_WIFI_NOT_INIT),
};
#undef SG_ERR_NAME

}  // namespace

extern "C" {

// ---------------------------------------------------------------- errors, logs, system
const char* esp_err_to_name(esp_err_t code) {
  for (const ErrName& e : kErrNames)
    if (e.code == code) return e.name;
  return "UNKNOWN ERROR";
}

void _esp_error_check_failed(esp_err_t rc, const char* file, int line, const char* function,
                             const char* expression) {
  std::fprintf(stderr, "ESP_ERROR_CHECK failed: %s at %s:%d in %s: %s\n", esp_err_to_name(rc), file, line,
               function, expression);
  std::abort();
}

void esp_log_level_set(const char* tag, esp_log_level_t level) {
  (void)tag;
  (void)level;
  world().calls.emplace_back("esp_log_level_set");
}

uint32_t esp_log_timestamp(void) { return static_cast<uint32_t>(world().now_us / 1000); }

// ESP_LOGx call this with ESP-IDF's line format: a level letter, the timestamp
// and the tag come first as arguments ("E (%lu) %s: <message>").
void esp_log_va(esp_log_config_t config, const char* tag, const char* format, va_list args) {
  char line[512];
  std::vsnprintf(line, sizeof line, format, args);
  std::string text = line;
  const std::string prefix = std::string(tag) + ": ";
  const size_t at = text.find(prefix);
  if (at != std::string::npos) text.erase(0, at + prefix.size());
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  // Keep only the message: ESP-IDF wraps it in colour codes when colours are on.
  const size_t esc = text.find("\033[0m");
  if (esc != std::string::npos) text.erase(esc);
  const auto level = static_cast<esp_log_level_t>(config.opts.log_level);
  world().logs.push_back(sgfake::LogLine{level, tag, text});
  // Tests read the lines from the world; SG_FAKE_LOG=1 also prints them.
  if (std::getenv("SG_FAKE_LOG") != nullptr) std::fprintf(stderr, "[%s] %s\n", tag, text.c_str());
}

void esp_log(esp_log_config_t config, const char* tag, const char* format, ...) {
  va_list args;
  va_start(args, format);
  esp_log_va(config, tag, format, args);
  va_end(args);
}

void esp_restart(void) { std::abort(); }

// ---------------------------------------------------------------- host port layer
void sg_host_port_enter_critical(portMUX_TYPE* mux) { ++mux->count; }
void sg_host_port_exit_critical(portMUX_TYPE* mux) { --mux->count; }
void sg_host_port_yield(void) { world().calls.emplace_back("portYIELD"); }
BaseType_t sg_host_port_in_isr(void) { return world().in_wifi_callback > 0 ? pdTRUE : pdFALSE; }

size_t heap_caps_get_largest_free_block(uint32_t caps) {
  (void)caps;
  return 110 * 1024;
}
size_t heap_caps_get_free_size(uint32_t caps) {
  (void)caps;
  return 200 * 1024;
}


// ---------------------------------------------------------------- UART / USB
esp_err_t uart_driver_install(uart_port_t port, int rx_buffer_size, int tx_buffer_size, int queue_size,
                              QueueHandle_t* uart_queue, int intr_alloc_flags) {
  SG_ENTER();
  (void)rx_buffer_size;
  (void)queue_size;
  (void)uart_queue;
  (void)intr_alloc_flags;
  world().uart_installed[port] = true;
  world().uart_tx_free = static_cast<size_t>(tx_buffer_size);
  return ESP_OK;
}
esp_err_t uart_driver_delete(uart_port_t port) {
  SG_ENTER();
  world().uart_installed[port] = false;
  return ESP_OK;
}
esp_err_t uart_param_config(uart_port_t port, const uart_config_t* cfg) {
  SG_ENTER();
  (void)port;
  world().uart_baud = cfg->baud_rate;
  return ESP_OK;
}
esp_err_t uart_set_pin(uart_port_t port, int tx, int rx, int rts, int cts) {
  SG_ENTER();
  (void)port;
  (void)tx;
  (void)rx;
  (void)rts;
  (void)cts;
  return ESP_OK;
}
int uart_read_bytes(uart_port_t port, void* buf, uint32_t length, TickType_t ticks_to_wait) {
  world().calls.emplace_back("uart_read_bytes");
  (void)port;
  if (ticks_to_wait != 0) world().calls.emplace_back("uart_read_bytes:BLOCKING");
  auto& rx = world().serial_rx;
  const size_t n = std::min<size_t>(length, rx.size());
  if (n > 0) std::memcpy(buf, rx.data(), n);
  rx.erase(rx.begin(), rx.begin() + static_cast<long>(n));
  return static_cast<int>(n);
}
int uart_write_bytes(uart_port_t port, const void* src, size_t size) {
  world().calls.emplace_back("uart_write_bytes");
  (void)port;
  auto& w = world();
  if (size > w.uart_tx_free) w.calls.emplace_back("uart_write_bytes:WOULD_BLOCK");
  const auto* p = static_cast<const uint8_t*>(src);
  w.serial_tx.insert(w.serial_tx.end(), p, p + size);
  return static_cast<int>(size);
}
esp_err_t uart_get_tx_buffer_free_size(uart_port_t port, size_t* size) {
  SG_ENTER();
  (void)port;
  *size = world().uart_tx_free;
  return ESP_OK;
}

#if SOC_USB_SERIAL_JTAG_SUPPORTED
esp_err_t usb_serial_jtag_driver_install(usb_serial_jtag_driver_config_t* cfg) {
  SG_ENTER();
  (void)cfg;
  ++world().usb_installed;
  return ESP_OK;
}
int usb_serial_jtag_read_bytes(void* buf, uint32_t length, TickType_t ticks_to_wait) {
  world().calls.emplace_back("usb_serial_jtag_read_bytes");
  (void)ticks_to_wait;
  auto& rx = world().serial_rx;
  const size_t n = std::min<size_t>(length, rx.size());
  if (n > 0) std::memcpy(buf, rx.data(), n);
  rx.erase(rx.begin(), rx.begin() + static_cast<long>(n));
  return static_cast<int>(n);
}
int usb_serial_jtag_write_bytes(const void* src, size_t size, TickType_t ticks_to_wait) {
  world().calls.emplace_back("usb_serial_jtag_write_bytes");
  (void)ticks_to_wait;
  const size_t n = std::min(size, world().usb_accept);
  const auto* p = static_cast<const uint8_t*>(src);
  world().serial_tx.insert(world().serial_tx.end(), p, p + n);
  return static_cast<int>(n);
}
#endif

// ---------------------------------------------------------------- esp_timer
esp_err_t esp_timer_create(const esp_timer_create_args_t* args, esp_timer_handle_t* out) {
  SG_ENTER();
  auto t = std::make_unique<sgfake::EspTimer>();
  t->args = *args;
  *out = reinterpret_cast<esp_timer_handle_t>(t.get());
  world().esp_timers.push_back(std::move(t));
  return ESP_OK;
}
esp_err_t esp_timer_start_periodic(esp_timer_handle_t timer, uint64_t period) {
  SG_ENTER();
  auto* t = as<sgfake::EspTimer>(timer);
  if (t->active) return ESP_ERR_INVALID_STATE;
  t->active = true;
  t->periodic = true;
  t->period_us = period;
  return ESP_OK;
}
esp_err_t esp_timer_restart(esp_timer_handle_t timer, uint64_t timeout_us) {
  SG_ENTER();
  auto* t = as<sgfake::EspTimer>(timer);
  if (!t->active) return ESP_ERR_INVALID_STATE;
  t->period_us = timeout_us;
  return ESP_OK;
}
esp_err_t esp_timer_stop(esp_timer_handle_t timer) {
  SG_ENTER();
  auto* t = as<sgfake::EspTimer>(timer);
  if (!t->active) return ESP_ERR_INVALID_STATE;
  t->active = false;
  return ESP_OK;
}
esp_err_t esp_timer_delete(esp_timer_handle_t timer) {
  SG_ENTER();
  auto* t = as<sgfake::EspTimer>(timer);
  if (t->active) return ESP_ERR_INVALID_STATE;
  t->deleted = true;
  return ESP_OK;
}
int64_t esp_timer_get_time(void) { return world().now_us; }

// ---------------------------------------------------------------- task watchdog
esp_err_t esp_task_wdt_init(const esp_task_wdt_config_t* config) {
  SG_ENTER();
  if (world().twdt_initialized) return ESP_ERR_INVALID_STATE;
  world().twdt_initialized = true;
  world().twdt = *config;
  return ESP_OK;
}
esp_err_t esp_task_wdt_reconfigure(const esp_task_wdt_config_t* config) {
  SG_ENTER();
  if (!world().twdt_initialized) return ESP_ERR_INVALID_STATE;
  world().twdt = *config;
  return ESP_OK;
}
esp_err_t esp_task_wdt_add(TaskHandle_t task) {
  SG_ENTER();
  world().twdt_tasks.push_back(task ? task : reinterpret_cast<TaskHandle_t>(world().current_task));
  return ESP_OK;
}
esp_err_t esp_task_wdt_reset(void) {
  SG_ENTER();
  ++world().twdt_resets;
  return ESP_OK;
}
esp_err_t esp_task_wdt_delete(TaskHandle_t task) {
  SG_ENTER();
  (void)task;
  return ESP_OK;
}

// ---------------------------------------------------------------- FreeRTOS
BaseType_t xTaskCreatePinnedToCore(TaskFunction_t fn, const char* const name, const uint32_t stack, void* const arg,
                                   UBaseType_t prio, TaskHandle_t* const created, const BaseType_t core) {
  world().calls.emplace_back("xTaskCreatePinnedToCore");
  auto t = std::make_unique<sgfake::Task>();
  t->fn = fn;
  t->arg = arg;
  t->name = name;
  t->stack = stack;
  t->prio = prio;
  t->core = core;
  if (created) *created = reinterpret_cast<TaskHandle_t>(t.get());
  world().tasks.push_back(std::move(t));
  return pdPASS;  // the task is not run: tests call its pieces directly
}
void vTaskDelete(TaskHandle_t task) {
  (void)task;
  world().calls.emplace_back("vTaskDelete");
}
void vTaskDelay(const TickType_t ticks) {
  world().calls.emplace_back("vTaskDelay");
  world().now_us += static_cast<int64_t>(ticks) * 1000000 / configTICK_RATE_HZ;
}
TaskHandle_t xTaskGetCurrentTaskHandle(void) { return reinterpret_cast<TaskHandle_t>(world().current_task); }
// ulTaskNotifyTake and xTaskNotifyGive are macros over these two.
uint32_t ulTaskGenericNotifyTake(UBaseType_t index, BaseType_t clear, TickType_t wait) {
  world().calls.emplace_back("ulTaskNotifyTake");
  (void)index;
  (void)wait;
  auto* t = world().current_task;
  const uint32_t n = t->notifications;
  t->notifications = clear ? 0 : (n > 0 ? n - 1 : 0);
  return n;
}
BaseType_t xTaskGenericNotify(TaskHandle_t task, UBaseType_t index, uint32_t value, eNotifyAction action,
                              uint32_t* previous) {
  world().calls.emplace_back("xTaskNotifyGive");
  (void)index;
  (void)value;
  if (previous != nullptr) *previous = reinterpret_cast<sgfake::Task*>(task)->notifications;
  if (action != eIncrement) return pdFAIL;  // the glue only ever gives
  ++reinterpret_cast<sgfake::Task*>(task)->notifications;
  return pdPASS;
}

// ---------------------------------------------------------------- NVS
esp_err_t nvs_flash_init(void) {
  SG_ENTER();
  return ESP_OK;
}
esp_err_t nvs_flash_erase(void) {
  SG_ENTER();
  world().nvs.clear();
  return ESP_OK;
}
esp_err_t nvs_open(const char* ns, nvs_open_mode_t mode, nvs_handle_t* out) {
  SG_ENTER();
  (void)mode;
  if (std::strlen(ns) > 15) return ESP_ERR_NVS_INVALID_LENGTH;
  world().nvs_namespace = ns;
  *out = 1;
  return ESP_OK;
}
void nvs_close(nvs_handle_t handle) {
  (void)handle;
  world().calls.emplace_back("nvs_close");
}
esp_err_t nvs_set_blob(nvs_handle_t handle, const char* key, const void* value, size_t length) {
  SG_ENTER();
  (void)handle;
  auto& w = world();
  if (!w.powered) return ESP_FAIL;
  if (std::strlen(key) > 15) return ESP_ERR_NVS_INVALID_LENGTH;
  std::vector<uint8_t>& entry = w.nvs[w.nvs_namespace + "/" + key];
  const std::vector<uint8_t> old = entry;
  const auto* src = static_cast<const uint8_t*>(value);
  // Byte by byte, so a power cut leaves new bytes followed by old ones.
  std::vector<uint8_t> next(old);
  for (size_t i = 0; i < length; ++i) {
    if (w.write_budget == 0) {
      w.powered = false;
      entry = next;
      return ESP_FAIL;
    }
    if (w.write_budget > 0) --w.write_budget;
    if (i < next.size()) next[i] = src[i]; else next.push_back(src[i]);
  }
  next.resize(length);
  entry = next;
  return ESP_OK;
}
esp_err_t nvs_get_blob(nvs_handle_t handle, const char* key, void* out_value, size_t* length) {
  SG_ENTER();
  (void)handle;
  auto& w = world();
  auto it = w.nvs.find(w.nvs_namespace + "/" + key);
  if (it == w.nvs.end()) return ESP_ERR_NVS_NOT_FOUND;
  if (out_value == nullptr) {
    *length = it->second.size();
    return ESP_OK;
  }
  if (*length < it->second.size()) return ESP_ERR_NVS_INVALID_LENGTH;
  std::memcpy(out_value, it->second.data(), it->second.size());
  *length = it->second.size();
  return ESP_OK;
}
esp_err_t nvs_commit(nvs_handle_t handle) {
  SG_ENTER();
  (void)handle;
  auto& w = world();
  if (!w.powered) return ESP_FAIL;
  if (w.write_budget == 0) {
    w.powered = false;
    return ESP_FAIL;
  }
  if (w.write_budget > 0) --w.write_budget;
  return ESP_OK;
}

// ---------------------------------------------------------------- Wi-Fi / ESP-NOW
// WIFI_INIT_CONFIG_DEFAULT() takes the addresses of the Wi-Fi library's OS
// adapter and crypto tables; the fake only needs them to exist.
wifi_osi_funcs_t g_wifi_osi_funcs = {};
const wpa_crypto_funcs_t g_wifi_default_wpa_crypto_funcs = {};

esp_err_t esp_netif_init(void) {
  SG_ENTER();
  return ESP_OK;
}
esp_err_t esp_event_loop_create_default(void) {
  SG_ENTER();
  return ESP_OK;
}
esp_err_t esp_wifi_init(const wifi_init_config_t* config) {
  SG_ENTER();
  return config->magic == WIFI_INIT_CONFIG_MAGIC ? ESP_OK : ESP_ERR_INVALID_ARG;
}
esp_err_t esp_wifi_set_storage(wifi_storage_t storage) {
  SG_ENTER();
  (void)storage;
  return ESP_OK;
}
esp_err_t esp_wifi_set_mode(wifi_mode_t mode) {
  SG_ENTER();
  (void)mode;
  return ESP_OK;
}
esp_err_t esp_wifi_start(void) {
  SG_ENTER();
  return ESP_OK;
}
esp_err_t esp_wifi_set_channel(uint8_t primary, wifi_second_chan_t second) {
  SG_ENTER();
  (void)second;
  if (sgfake::find_call("esp_wifi_start") < 0) return ESP_ERR_INVALID_STATE;  // only after start
  world().wifi_channel = primary;
  return ESP_OK;
}
esp_err_t esp_wifi_set_ps(wifi_ps_type_t type) {
  SG_ENTER();
  (void)type;
  return ESP_OK;
}
esp_err_t esp_now_init(void) {
  SG_ENTER();
  world().espnow_init = true;
  return ESP_OK;
}
esp_err_t esp_now_deinit(void) {
  SG_ENTER();
  world().espnow_init = false;
  world().recv_cb = nullptr;
  world().send_cb = nullptr;
  world().peers.clear();
  return ESP_OK;
}
esp_err_t esp_now_register_recv_cb(esp_now_recv_cb_t cb) {
  SG_ENTER();
  world().recv_cb = cb;
  return ESP_OK;
}
esp_err_t esp_now_unregister_recv_cb(void) {
  SG_ENTER();
  world().recv_cb = nullptr;
  return ESP_OK;
}
esp_err_t esp_now_register_send_cb(esp_now_send_cb_t cb) {
  SG_ENTER();
  world().send_cb = cb;
  return ESP_OK;
}
esp_err_t esp_now_unregister_send_cb(void) {
  SG_ENTER();
  world().send_cb = nullptr;
  return ESP_OK;
}
esp_err_t esp_now_add_peer(const esp_now_peer_info_t* peer) {
  SG_ENTER();
  if (!world().espnow_init) return ESP_ERR_ESPNOW_NOT_INIT;
  world().peers.push_back(*peer);
  return ESP_OK;
}
esp_err_t esp_now_set_peer_rate_config(const uint8_t* peer_addr, esp_now_rate_config_t* config) {
  SG_ENTER();
  auto& w = world();
  if (!w.espnow_init) return ESP_ERR_ESPNOW_NOT_INIT;
  if (peer_addr == nullptr || config == nullptr) return ESP_ERR_ESPNOW_ARG;
  bool known = false;
  for (const auto& p : w.peers) known = known || std::memcmp(p.peer_addr, peer_addr, 6) == 0;
  if (!known) return ESP_ERR_ESPNOW_NOT_FOUND;
  w.peer_rates.push_back(*config);
  return ESP_OK;
}
esp_err_t esp_now_send(const uint8_t* peer_addr, const uint8_t* data, size_t len) {
  auto& w = world();
  if (w.in_wifi_callback > 0) ++w.sends_from_callback;
  SG_ENTER();
  if (!w.espnow_init) return ESP_ERR_ESPNOW_NOT_INIT;
  if (len > ESP_NOW_MAX_DATA_LEN) return ESP_ERR_ESPNOW_ARG;
  bool known = false;
  for (const auto& p : w.peers) known = known || std::memcmp(p.peer_addr, peer_addr, 6) == 0;
  if (!known) return ESP_ERR_ESPNOW_NOT_FOUND;
  w.sent.emplace_back(data, data + len);
  return ESP_OK;
}

}  // extern "C"
