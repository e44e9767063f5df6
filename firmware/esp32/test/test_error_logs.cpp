// Errors that say where: when an ESP-IDF call fails, the glue logs the call
// and the error's name under its own file's tag before handing the error on,
// so a boot that aborts names the driver call, not only the start-up step.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "fake_idf.hpp"
#include "sg_esp/encoder_as5600.hpp"
#include "sg_esp/encoder_pcnt.hpp"
#include "sg_esp/platform.hpp"
#include "sg_esp/pwm_mcpwm.hpp"
#include "sg_esp/radio_espnow.hpp"
#include "sg_esp/serial_port.hpp"
#include "sg_esp/store_nvs.hpp"
#include "sg_esp/timing.hpp"

using namespace sg::esp;

namespace {

PwmConfig two_leg_pwm() {
  PwmConfig c;
  c.left = PwmLegPins{18, 19, false};
  c.right = PwmLegPins{20, 21, true};
  c.enable_gpio = 22;
  return c;
}

PcntEncoderConfig two_leg_pcnt() {
  PcntEncoderConfig c;
  c.left = PcntLegConfig{0, 1, 4200, false};
  c.right = PcntLegConfig{2, 3, 4200, true};
  return c;
}

size_t error_lines() {
  size_t n = 0;
  for (const auto& line : sgfake::world().logs) n += line.level == ESP_LOG_ERROR ? 1 : 0;
  return n;
}

// The log line for a failed call: under `tag`, naming the call and the error.
void check_logged(const std::string& tag, const std::string& call, const std::string& error) {
  INFO("logs: ", [] {
    std::string all;
    for (const auto& l : sgfake::world().logs) all += "[" + l.tag + "] " + l.text + "\n";
    return all;
  }());
  CHECK(sgfake::find_log(tag, {call + "(", "failed", error}) >= 0);
}

}  // namespace

TEST_CASE("error logs: a start-up that works logs no error") {
  sgfake::reset();
  PwmHandle pwm = nullptr;
  REQUIRE(pwm_create(two_leg_pwm(), &pwm) == ESP_OK);
  PcntEncoderHandle enc = nullptr;
  REQUIRE(pcnt_encoder_create(two_leg_pcnt(), &enc) == ESP_OK);
  REQUIRE(wifi_start_for_espnow(1) == ESP_OK);
  CHECK(error_lines() == 0);
  CHECK(pcnt_encoder_delete(enc) == ESP_OK);
  CHECK(pwm_delete(pwm) == ESP_OK);
}

TEST_CASE("error logs: each failing driver call is named with esp_err_to_name under its file's tag") {
  struct Case {
    const char* call;
    esp_err_t err;
    const char* error_name;
    const char* tag;
  };
  const Case cases[] = {
      {"mcpwm_new_timer", ESP_ERR_NOT_FOUND, "ESP_ERR_NOT_FOUND", "sg_pwm"},
      {"mcpwm_operator_connect_timer", ESP_ERR_INVALID_ARG, "ESP_ERR_INVALID_ARG", "sg_pwm"},
      {"mcpwm_timer_enable", ESP_ERR_INVALID_STATE, "ESP_ERR_INVALID_STATE", "sg_pwm"},
      {"pcnt_new_unit", ESP_ERR_NO_MEM, "ESP_ERR_NO_MEM", "sg_pcnt"},
      {"pcnt_unit_enable", ESP_ERR_INVALID_STATE, "ESP_ERR_INVALID_STATE", "sg_pcnt"},
      {"esp_wifi_init", ESP_ERR_NO_MEM, "ESP_ERR_NO_MEM", "sg_platform"},
      {"esp_wifi_set_channel", ESP_ERR_INVALID_ARG, "ESP_ERR_INVALID_ARG", "sg_platform"},
      {"esp_now_init", ESP_ERR_NO_MEM, "ESP_ERR_NO_MEM", "sg_radio"},
      {"uart_param_config", ESP_ERR_INVALID_ARG, "ESP_ERR_INVALID_ARG", "sg_serial"},
      {"nvs_open", ESP_ERR_NVS_NOT_FOUND, "ESP_ERR_NVS_NOT_FOUND", "sg_store"},
      {"esp_timer_create", ESP_ERR_NO_MEM, "ESP_ERR_NO_MEM", "sg_timing"},
      {"i2c_new_master_bus", ESP_ERR_INVALID_STATE, "ESP_ERR_INVALID_STATE", "sg_as5600"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.call);
    sgfake::reset();
    sgfake::fail_next(c.call, c.err);
    const std::string tag = c.tag;
    esp_err_t got = ESP_OK;
    if (tag == "sg_pwm") {
      PwmHandle pwm = nullptr;
      got = pwm_create(two_leg_pwm(), &pwm);
    } else if (tag == "sg_pcnt") {
      PcntEncoderHandle enc = nullptr;
      got = pcnt_encoder_create(two_leg_pcnt(), &enc);
    } else if (tag == "sg_platform") {
      got = wifi_start_for_espnow(1);
    } else if (tag == "sg_radio") {
      RadioHandle radio = nullptr;
      got = radio_create(RadioConfig{}, &radio);
    } else if (tag == "sg_serial") {
      SerialConfig cfg;
      cfg.kind = SerialKind::uart;
      SerialHandle serial = nullptr;
      got = serial_create(cfg, &serial);
    } else if (tag == "sg_store") {
      StoreHandle store = nullptr;
      got = store_create(StoreConfig{}, &store);
    } else if (tag == "sg_timing") {
      sgfake::Task control;
      TickTimerConfig cfg;
      cfg.task = reinterpret_cast<TaskHandle_t>(&control);
      TickTimerHandle tick = nullptr;
      got = tick_timer_create(cfg, &tick);
    } else if (tag == "sg_as5600") {
      As5600EncoderConfig cfg;
      cfg.left = As5600LegConfig{0, 6, 7, 0, false};
      cfg.right = As5600LegConfig{1, 8, 9, 0, true};
      As5600EncoderHandle enc = nullptr;
      got = as5600_encoder_create(cfg, &enc);
    }
    // The error itself reaches the caller unchanged, after the log line.
    CHECK(got == c.err);
    check_logged(tag, c.call, c.error_name);
  }
}

TEST_CASE("error logs: a failed run-time read is logged too, and still reaches the core as a Status") {
  sgfake::reset();
  PcntEncoderHandle enc = nullptr;
  REQUIRE(pcnt_encoder_create(two_leg_pcnt(), &enc) == ESP_OK);
  sgfake::fail_next("pcnt_unit_get_count", ESP_ERR_TIMEOUT);
  float angle = 0;
  CHECK(pcnt_encoder_input(enc).read_angle(sg::Side::left, &angle) == sg::Status::timeout);
  check_logged("sg_pcnt", "pcnt_unit_get_count", "ESP_ERR_TIMEOUT");
  CHECK(pcnt_encoder_delete(enc) == ESP_OK);
}

TEST_CASE("error logs: expected outcomes are not errors (empty store slot, ESP-NOW out of buffers)") {
  sgfake::reset();
  StoreHandle store = nullptr;
  REQUIRE(store_create(StoreConfig{}, &store) == ESP_OK);
  uint8_t buf[8];
  size_t len = 0;
  CHECK(store_interface(store).load(sg::StoreKey{}, buf, sizeof buf, &len) == sg::Status::not_found);
  RadioHandle radio = nullptr;
  REQUIRE(radio_create(RadioConfig{}, &radio) == ESP_OK);
  sgfake::fail_next("esp_now_send", ESP_ERR_ESPNOW_NO_MEM);
  const uint8_t frame[4] = {1, 2, 3, 4};
  CHECK(radio_interface(radio).send(frame, sizeof frame) == sg::Status::ok);  // kept for the next pump
  CHECK(error_lines() == 0);
  CHECK(radio_delete(radio) == ESP_OK);
  CHECK(store_delete(store) == ESP_OK);
}
