// Clock, tick timer, task watchdog, serial link and the Wi-Fi start-up order.
#include <doctest/doctest.h>

#include <vector>

#include "fake_idf.hpp"
#include "sg/proto/messages.hpp"
#include "sg_esp/board_pins.hpp"
#include "sg_esp/platform.hpp"
#include "sg_esp/serial_port.hpp"
#include "sg_esp/timing.hpp"

using namespace sg::esp;

TEST_CASE("clock: now_us is esp_timer_get_time") {
  sgfake::reset();
  EspClock clock;
  sgfake::world().now_us = 123456789;
  CHECK(clock.now_us() == 123456789u);
}

TEST_CASE("tick timer: periodic esp_timer at the paper's 75 ms whose callback only notifies") {
  sgfake::reset();
  auto& w = sgfake::world();
  TickTimerConfig cfg;
  CHECK(cfg.period_us == sg::proto::kTickDefaultUs);
  sgfake::Task control;
  cfg.task = reinterpret_cast<TaskHandle_t>(&control);
  TickTimerHandle tick = nullptr;
  REQUIRE(tick_timer_create(cfg, &tick) == ESP_OK);
  REQUIRE(w.esp_timers.size() == 1);
  const auto& t = *w.esp_timers[0];
  CHECK(t.active);
  CHECK(t.periodic);
  CHECK(t.period_us == 75000u);
  CHECK(t.args.dispatch_method == ESP_TIMER_TASK);
  CHECK(t.args.skip_unhandled_events);

  const size_t before = w.calls.size();
  sgfake::fire_esp_timer(0);
  sgfake::fire_esp_timer(0);
  REQUIRE(w.calls.size() == before + 2);
  CHECK(w.calls[before] == "xTaskNotifyGive");  // and nothing else
  CHECK(w.calls[before + 1] == "xTaskNotifyGive");
  CHECK(control.notifications == 2);

  CHECK(tick_timer_set_period(tick, sg::proto::kTickMinUs) == ESP_OK);
  CHECK(w.esp_timers[0]->period_us == sg::proto::kTickMinUs);
  CHECK(tick_timer_period_us(tick) == sg::proto::kTickMinUs);
  const size_t restarts = sgfake::count_calls("esp_timer_restart");
  CHECK(tick_timer_set_period(tick, sg::proto::kTickMinUs) == ESP_OK);  // unchanged: no restart
  CHECK(sgfake::count_calls("esp_timer_restart") == restarts);
  CHECK(tick_timer_delete(tick) == ESP_OK);
  CHECK(w.esp_timers[0]->deleted);
}

TEST_CASE("watchdog: reconfigured, not re-initialised; the control task subscribes and feeds") {
  sgfake::reset();
  auto& w = sgfake::world();
  WatchdogConfig cfg;
  REQUIRE(watchdog_configure(cfg) == ESP_OK);
  CHECK(sgfake::count_calls("esp_task_wdt_reconfigure") == 1);
  CHECK(sgfake::count_calls("esp_task_wdt_init") == 0);
  CHECK(w.twdt.timeout_ms == cfg.timeout_ms);
  CHECK(w.twdt.timeout_ms > sg::proto::kTickMaxUs / 1000);  // longer than any tick
  CHECK(w.twdt.trigger_panic);
  CHECK(w.twdt.idle_core_mask == (1u << SOC_CPU_CORES_NUM) - 1u);
  REQUIRE(watchdog_watch_this_task() == ESP_OK);
  CHECK(w.twdt_tasks.size() == 1);
  REQUIRE(watchdog_feed() == ESP_OK);
  CHECK(w.twdt_resets == 1);

  // Only an image built without the boot-time TWDT initialises it here.
  sgfake::reset();
  sgfake::world().twdt_initialized = false;
  REQUIRE(watchdog_configure(cfg) == ESP_OK);
  CHECK(sgfake::count_calls("esp_task_wdt_init") == 1);
}

TEST_CASE("serial: UART at 921600 8N1, reads never wait, writes never block or go out partially") {
  sgfake::reset();
  auto& w = sgfake::world();
  SerialConfig cfg;
  cfg.kind = SerialKind::uart;
  cfg.tx_gpio = 1;
  cfg.rx_gpio = 3;
  SerialHandle serial = nullptr;
  REQUIRE(serial_create(cfg, &serial) == ESP_OK);
  CHECK(w.uart_installed[0]);
  CHECK(w.uart_baud == 921600);
  sg::SerialLink& link = serial_link(serial);

  uint8_t buf[64];
  CHECK(link.read(buf, sizeof buf) == 0);
  w.serial_rx = {1, 2, 0, 4};
  CHECK(link.read(buf, sizeof buf) == 4);
  CHECK(buf[3] == 4);
  CHECK(sgfake::find_call("uart_read_bytes:BLOCKING") < 0);

  const std::vector<uint8_t> frame(100, 0x55);
  CHECK(link.write(frame.data(), frame.size()) == sg::Status::ok);
  CHECK(w.serial_tx == frame);
  w.uart_tx_free = 99;  // one byte short
  CHECK(link.write(frame.data(), frame.size()) == sg::Status::busy);
  CHECK(w.serial_tx.size() == frame.size());  // nothing partial
  CHECK(sgfake::find_call("uart_write_bytes:WOULD_BLOCK") < 0);
  CHECK(serial_delete(serial) == ESP_OK);
}

TEST_CASE("serial: USB-Serial/JTAG where the chip has it") {
  sgfake::reset();
  SerialConfig cfg;
  cfg.kind = SerialKind::usb_serial_jtag;
  SerialHandle serial = nullptr;
#if SOC_USB_SERIAL_JTAG_SUPPORTED
  REQUIRE(serial_create(cfg, &serial) == ESP_OK);
  auto& w = sgfake::world();
  CHECK(w.usb_installed == 1);
  sg::SerialLink& link = serial_link(serial);
  const std::vector<uint8_t> frame(64, 0xAA);
  CHECK(link.write(frame.data(), frame.size()) == sg::Status::ok);
  w.usb_accept = 10;  // host not reading: a short write is an error, not success
  CHECK(link.write(frame.data(), frame.size()) == sg::Status::io_error);
  w.serial_rx = {9, 8, 7};
  uint8_t buf[8];
  CHECK(link.read(buf, sizeof buf) == 3);
  CHECK(serial_delete(serial) == ESP_OK);
#else
  CHECK(serial_create(cfg, &serial) == ESP_ERR_NOT_SUPPORTED);
  CHECK(serial == nullptr);
#endif
}

TEST_CASE("platform: Wi-Fi station on a fixed channel, set after start, before ESP-NOW") {
  sgfake::reset();
  auto& w = sgfake::world();
  REQUIRE(nvs_start() == ESP_OK);
  REQUIRE(wifi_start_for_espnow(6) == ESP_OK);
  const char* order[] = {"nvs_flash_init",  "esp_netif_init",       "esp_event_loop_create_default",
                         "esp_wifi_init",   "esp_wifi_set_storage", "esp_wifi_set_mode",
                         "esp_wifi_start",  "esp_wifi_set_channel", "esp_wifi_set_ps"};
  size_t from = 0;
  for (const char* fn : order) {
    const long at = sgfake::find_call(fn, from);
    INFO("expected ", fn);
    REQUIRE(at >= 0);
    from = static_cast<size_t>(at) + 1;
  }
  CHECK(w.wifi_channel == 6);
  CHECK(wifi_start_for_espnow(0) == ESP_ERR_INVALID_ARG);
  CHECK(wifi_start_for_espnow(14) == ESP_ERR_INVALID_ARG);
}

TEST_CASE("platform: a full or outdated NVS partition is erased and re-initialised") {
  sgfake::reset();
  sgfake::fail_next("nvs_flash_init", ESP_ERR_NVS_NO_FREE_PAGES);
  CHECK(nvs_start() == ESP_OK);
  CHECK(sgfake::count_calls("nvs_flash_erase") == 1);
  CHECK(sgfake::count_calls("nvs_flash_init") == 2);
  sgfake::reset();
  sgfake::fail_next("nvs_flash_init", ESP_FAIL);
  CHECK(nvs_start() == ESP_FAIL);
  CHECK(sgfake::count_calls("nvs_flash_erase") == 0);
}

// Pin rules for the classic ESP32 (see board_pins.hpp), checked on the defaults.
#if CONFIG_IDF_TARGET_ESP32
namespace {
constexpr bool is_flash_pin(int p) { return p >= 6 && p <= 11; }
constexpr bool is_input_only(int p) { return p >= 34 && p <= 39; }
constexpr bool is_strapping(int p) { return p == 0 || p == 2 || p == 5 || p == 12 || p == 15; }
constexpr bool ok_output(int p) { return p >= 0 && !is_flash_pin(p) && !is_input_only(p) && !is_strapping(p); }
constexpr bool ok_input(int p) { return p >= 0 && !is_flash_pin(p) && !is_strapping(p); }
}  // namespace
static_assert(ok_output(SG_PIN_LEFT_IN1) && ok_output(SG_PIN_LEFT_IN2), "left bridge pins");
static_assert(ok_output(SG_PIN_RIGHT_IN1) && ok_output(SG_PIN_RIGHT_IN2), "right bridge pins");
static_assert(ok_output(SG_PIN_BRIDGE_ENABLE), "bridge enable pin");
static_assert(ok_input(SG_PIN_LEFT_ENC_A) && ok_input(SG_PIN_LEFT_ENC_B), "left encoder pins");
static_assert(ok_input(SG_PIN_RIGHT_ENC_A) && ok_input(SG_PIN_RIGHT_ENC_B), "right encoder pins");
static_assert(ok_output(SG_PIN_LEFT_SDA) && ok_output(SG_PIN_LEFT_SCL), "left I2C (open drain needs output)");
static_assert(ok_output(SG_PIN_RIGHT_SDA) && ok_output(SG_PIN_RIGHT_SCL), "right I2C");
#endif

TEST_CASE("pins: no GPIO is used twice") {
  const int pins[] = {SG_PIN_LEFT_IN1,  SG_PIN_LEFT_IN2,   SG_PIN_RIGHT_IN1,  SG_PIN_RIGHT_IN2,
                      SG_PIN_BRIDGE_ENABLE, SG_PIN_LEFT_ENC_A, SG_PIN_LEFT_ENC_B, SG_PIN_RIGHT_ENC_A,
                      SG_PIN_RIGHT_ENC_B, SG_PIN_UART_TX,  SG_PIN_UART_RX};
  for (size_t i = 0; i < sizeof pins / sizeof pins[0]; ++i)
    for (size_t j = i + 1; j < sizeof pins / sizeof pins[0]; ++j) {
      INFO("pins #", i, " and #", j);
      CHECK(pins[i] != pins[j]);
    }
}
