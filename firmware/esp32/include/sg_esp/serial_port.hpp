// sg::SerialLink on a UART (921600 baud, 8N1) or, on chips that have it, the
// native USB-Serial/JTAG port (where the baud rate means nothing).
// Neither read() nor write() blocks: write() refuses a frame that does not
// fit the driver's TX buffer instead of waiting for room.
#pragma once

#include <cstddef>
#include <cstdint>

#include "driver/uart.h"
#include "esp_err.h"
#include "sg/hal.hpp"

namespace sg::esp {

enum class SerialKind : uint8_t { uart = 0, usb_serial_jtag = 1 };

struct SerialConfig {
  SerialKind kind = SerialKind::uart;
  uart_port_t uart_port = UART_NUM_0;
  int tx_gpio = -1;  ///< -1 keeps the port's default pin
  int rx_gpio = -1;
  int baud_rate = 921600;
  int rx_buffer_bytes = 4096;  ///< > one max serial frame (~1.3 KB) plus slack
  int tx_buffer_bytes = 4096;  ///< holds several telemetry frames (~800 B each at 128 nodes)
  uint32_t usb_write_wait_ms = 2;  ///< USB: bounded wait for FIFO room
};

struct SerialPort;
using SerialHandle = SerialPort*;

esp_err_t serial_create(const SerialConfig& config, SerialHandle* ret);
esp_err_t serial_delete(SerialHandle serial);
SerialLink& serial_link(SerialHandle serial);

}  // namespace sg::esp
