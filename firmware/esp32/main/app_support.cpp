// Configuration from board_pins.hpp and the few helpers both images share.
#include <cstdlib>

#include "apps.hpp"
#include "esp_log.h"
#include "sg_esp/board_pins.hpp"

namespace sg::esp {
namespace {
const char* const kTag = "sg_app";
}

PwmConfig default_pwm_config() {
  PwmConfig c;
  c.group_id = 0;
  c.mode = SG_BRIDGE_PWM_DIR ? BridgeMode::pwm_dir : BridgeMode::in1_in2;
  c.left = PwmLegPins{SG_PIN_LEFT_IN1, SG_PIN_LEFT_IN2, false};
  // The right motor faces the other way on the module, so it runs reversed
  // to move its leg forward.
  c.right = PwmLegPins{SG_PIN_RIGHT_IN1, SG_PIN_RIGHT_IN2, true};
  c.enable_gpio = SG_PIN_BRIDGE_ENABLE;
  c.resolution_hz = 20000000;
  c.period_ticks = proto::kTop;
  return c;
}

PcntEncoderConfig default_pcnt_config() {
  PcntEncoderConfig c;
  c.left = PcntLegConfig{SG_PIN_LEFT_ENC_A, SG_PIN_LEFT_ENC_B, SG_ENCODER_COUNTS_PER_REV, false};
  c.right = PcntLegConfig{SG_PIN_RIGHT_ENC_A, SG_PIN_RIGHT_ENC_B, SG_ENCODER_COUNTS_PER_REV, true};
  c.glitch_ns = 1000;
#if CONFIG_IDF_TARGET_ESP32
  c.internal_pullups = false;  // GPIO 34-39 have none: external pull-ups required
#else
  c.internal_pullups = true;
#endif
  return c;
}

As5600EncoderConfig default_as5600_config() {
  As5600EncoderConfig c;
  c.left = As5600LegConfig{0, SG_PIN_LEFT_SDA, SG_PIN_LEFT_SCL, 0, false};
  c.right = As5600LegConfig{1, SG_PIN_RIGHT_SDA, SG_PIN_RIGHT_SCL, 0, true};
  return c;
}

SerialConfig default_serial_config() {
  SerialConfig c;
  c.kind = SG_SERIAL_USB_JTAG ? SerialKind::usb_serial_jtag : SerialKind::uart;
  c.uart_port = UART_NUM_0;
  c.tx_gpio = SG_PIN_UART_TX;
  c.rx_gpio = SG_PIN_UART_RX;
  c.baud_rate = 921600;
  return c;
}

bool log_status(Status status, const char* what) {
  if (status == Status::ok) return true;
  ESP_LOGE(kTag, "%s: %s", what, status_name(status));
  return false;
}

void abort_on_error(esp_err_t err, const char* what) {
  if (err == ESP_OK) return;
  ESP_LOGE(kTag, "start-up failed: %s (%s)", what, esp_err_to_name(err));
  std::abort();
}

void silence_console_logs() { esp_log_level_set("*", ESP_LOG_NONE); }

}  // namespace sg::esp
