#include "sg_esp/serial_port.hpp"

#include <new>

#include "driver/uart.h"
#include "freertos/FreeRTOS.h"
#include "sg_esp/esp_status.hpp"
#include "soc/soc_caps.h"
#if SOC_USB_SERIAL_JTAG_SUPPORTED
#include "driver/usb_serial_jtag.h"
#endif

namespace sg::esp {
namespace {
const char* const kTag = "sg_serial";
}

struct SerialPort final : SerialLink {
  SerialConfig config{};

  size_t read(uint8_t* buf, size_t cap) override {
    if (buf == nullptr || cap == 0) return 0;
    int n = 0;
    if (config.kind == SerialKind::uart) {
      n = uart_read_bytes(config.uart_port, buf, static_cast<uint32_t>(cap), 0);
    }
#if SOC_USB_SERIAL_JTAG_SUPPORTED
    else {
      n = usb_serial_jtag_read_bytes(buf, static_cast<uint32_t>(cap), 0);
    }
#endif
    return n > 0 ? static_cast<size_t>(n) : 0;
  }

  Status write(const uint8_t* data, size_t len) override {
    if (len == 0) return Status::ok;
    if (data == nullptr) return Status::bad_field;
    if (config.kind == SerialKind::uart) {
      // uart_write_bytes would block until the ring has room; ask first.
      size_t room = 0;
      if (SG_ESP_CHECKED(kTag, uart_get_tx_buffer_free_size(config.uart_port, &room)) != ESP_OK) {
        return Status::io_error;
      }
      if (room < len) return Status::busy;
      const int n = uart_write_bytes(config.uart_port, data, len);
      return n == static_cast<int>(len) ? Status::ok : Status::io_error;
    }
#if SOC_USB_SERIAL_JTAG_SUPPORTED
    // The USB driver reports how much it took; a short write is an error (the
    // host's decoder drops the cut frame at the next delimiter).
    const int n = usb_serial_jtag_write_bytes(data, len, pdMS_TO_TICKS(config.usb_write_wait_ms));
    return n == static_cast<int>(len) ? Status::ok : Status::io_error;
#else
    return Status::unsupported;
#endif
  }
};

namespace {

esp_err_t start_uart(const SerialConfig& c) {
  uart_config_t uart_config = {};
  uart_config.baud_rate = c.baud_rate;
  uart_config.data_bits = UART_DATA_8_BITS;
  uart_config.parity = UART_PARITY_DISABLE;
  uart_config.stop_bits = UART_STOP_BITS_1;
  uart_config.flow_ctrl = UART_HW_FLOWCTRL_DISABLE;
  uart_config.source_clk = UART_SCLK_DEFAULT;
  SG_ESP_RETURN_ON_ERROR(kTag, uart_driver_install(c.uart_port, c.rx_buffer_bytes, c.tx_buffer_bytes, 0, nullptr, 0));
  esp_err_t err = SG_ESP_CHECKED(kTag, uart_param_config(c.uart_port, &uart_config));
  if (err == ESP_OK) {
    err = SG_ESP_CHECKED(kTag, uart_set_pin(c.uart_port, c.tx_gpio, c.rx_gpio, UART_PIN_NO_CHANGE, UART_PIN_NO_CHANGE));
  }
  if (err != ESP_OK) (void)SG_ESP_CHECKED(kTag, uart_driver_delete(c.uart_port));
  return err;
}

}  // namespace

esp_err_t serial_create(const SerialConfig& config, SerialHandle* ret) {
  if (ret == nullptr || config.rx_buffer_bytes <= 0 || config.tx_buffer_bytes <= 0 || config.baud_rate <= 0) {
    return ESP_ERR_INVALID_ARG;
  }
  esp_err_t err = ESP_ERR_NOT_SUPPORTED;
  if (config.kind == SerialKind::uart) {
    err = start_uart(config);
  } else {
#if SOC_USB_SERIAL_JTAG_SUPPORTED
    usb_serial_jtag_driver_config_t usb_config = {};
    usb_config.tx_buffer_size = static_cast<uint32_t>(config.tx_buffer_bytes);
    usb_config.rx_buffer_size = static_cast<uint32_t>(config.rx_buffer_bytes);
    err = SG_ESP_CHECKED(kTag, usb_serial_jtag_driver_install(&usb_config));
#endif
  }
  if (err != ESP_OK) return err;
  auto* serial = new (std::nothrow) SerialPort();
  if (serial == nullptr) return ESP_ERR_NO_MEM;
  serial->config = config;
  *ret = serial;
  return ESP_OK;
}

esp_err_t serial_delete(SerialHandle serial) {
  if (serial == nullptr) return ESP_ERR_INVALID_ARG;
  esp_err_t err = ESP_OK;
  if (serial->config.kind == SerialKind::uart) err = SG_ESP_CHECKED(kTag, uart_driver_delete(serial->config.uart_port));
  delete serial;
  return err;
}

SerialLink& serial_link(SerialHandle serial) { return *serial; }

}  // namespace sg::esp
