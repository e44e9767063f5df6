// Every GPIO the images use, in one place, per chip. Change pins here (or
// override a macro with build_flags = -DSG_PIN_...=N in platformio.ini).
//
// Rules behind the ESP32 (esp32dev / DevKitC) defaults (from the ESP32
// datasheet's pin list and the DevKitC user guide):
// - GPIO 6-11 belong to the SPI flash: never used.
// - GPIO 34-39 are input-only and have NO internal pull-ups: used only for the
//   quadrature encoder inputs, which therefore need external pull-ups
//   (4.7-10 kOhm to 3.3 V) unless the encoder has push-pull outputs.
// - Strapping pins 0, 2, 5, 12, 15 are avoided; 14 and 15 also toggle at boot.
// - ADC2 pins are unusable with Wi-Fi on; irrelevant here (digital only).
#pragma once

#include "sdkconfig.h"

#if CONFIG_IDF_TARGET_ESP32
// H-bridge inputs: IN1/IN2 per leg (or PWM/DIR in pwm_dir mode).
#define SG_PIN_LEFT_IN1_DEFAULT 25
#define SG_PIN_LEFT_IN2_DEFAULT 26
#define SG_PIN_RIGHT_IN1_DEFAULT 32
#define SG_PIN_RIGHT_IN2_DEFAULT 33
#define SG_PIN_BRIDGE_ENABLE_DEFAULT 23  // DRV8833 nSLEEP / TB6612 STBY, driven high
// Quadrature encoders (input-only pins: external pull-ups required).
#define SG_PIN_LEFT_ENC_A_DEFAULT 34
#define SG_PIN_LEFT_ENC_B_DEFAULT 35
#define SG_PIN_RIGHT_ENC_A_DEFAULT 36
#define SG_PIN_RIGHT_ENC_B_DEFAULT 39
// AS5600 alternative: one I2C bus per leg (the AS5600 address 0x36 is fixed).
#define SG_PIN_LEFT_SDA_DEFAULT 21
#define SG_PIN_LEFT_SCL_DEFAULT 22
#define SG_PIN_RIGHT_SDA_DEFAULT 18
#define SG_PIN_RIGHT_SCL_DEFAULT 19
// Protocol serial link on UART0 (the USB bridge of the DevKitC).
#define SG_PIN_UART_TX_DEFAULT 1
#define SG_PIN_UART_RX_DEFAULT 3
#define SG_SERIAL_USB_JTAG_DEFAULT 0

#elif CONFIG_IDF_TARGET_ESP32S3
// ESP32-S3-DevKitC-1: avoid strapping 0/3/45/46, USB 19/20, flash/PSRAM 26-37.
#define SG_PIN_LEFT_IN1_DEFAULT 4
#define SG_PIN_LEFT_IN2_DEFAULT 5
#define SG_PIN_RIGHT_IN1_DEFAULT 6
#define SG_PIN_RIGHT_IN2_DEFAULT 7
#define SG_PIN_BRIDGE_ENABLE_DEFAULT 21
#define SG_PIN_LEFT_ENC_A_DEFAULT 15
#define SG_PIN_LEFT_ENC_B_DEFAULT 16
#define SG_PIN_RIGHT_ENC_A_DEFAULT 17
#define SG_PIN_RIGHT_ENC_B_DEFAULT 18
#define SG_PIN_LEFT_SDA_DEFAULT 8
#define SG_PIN_LEFT_SCL_DEFAULT 9
#define SG_PIN_RIGHT_SDA_DEFAULT 10
#define SG_PIN_RIGHT_SCL_DEFAULT 11
#define SG_PIN_UART_TX_DEFAULT 43
#define SG_PIN_UART_RX_DEFAULT 44
#define SG_SERIAL_USB_JTAG_DEFAULT 1  // the "USB" connector (303A:1001)

#elif CONFIG_IDF_TARGET_ESP32C6
// ESP32-C6-DevKitC-1: avoid strapping 4/5/8/9/15, USB 12/13, flash 24-30.
// Only one HP I2C controller: the AS5600 option needs both legs on one bus
// behind a mux, which this firmware does not drive, so use PCNT encoders here.
#define SG_PIN_LEFT_IN1_DEFAULT 18
#define SG_PIN_LEFT_IN2_DEFAULT 19
#define SG_PIN_RIGHT_IN1_DEFAULT 20
#define SG_PIN_RIGHT_IN2_DEFAULT 21
#define SG_PIN_BRIDGE_ENABLE_DEFAULT 22
#define SG_PIN_LEFT_ENC_A_DEFAULT 0
#define SG_PIN_LEFT_ENC_B_DEFAULT 1
#define SG_PIN_RIGHT_ENC_A_DEFAULT 2
#define SG_PIN_RIGHT_ENC_B_DEFAULT 3
#define SG_PIN_LEFT_SDA_DEFAULT 6
#define SG_PIN_LEFT_SCL_DEFAULT 7
#define SG_PIN_RIGHT_SDA_DEFAULT -1
#define SG_PIN_RIGHT_SCL_DEFAULT -1
#define SG_PIN_UART_TX_DEFAULT 16
#define SG_PIN_UART_RX_DEFAULT 17
#define SG_SERIAL_USB_JTAG_DEFAULT 1

#else
#error "syncgraph: no pin map for this chip; add one to board_pins.hpp"
#endif

#ifndef SG_PIN_LEFT_IN1
#define SG_PIN_LEFT_IN1 SG_PIN_LEFT_IN1_DEFAULT
#endif
#ifndef SG_PIN_LEFT_IN2
#define SG_PIN_LEFT_IN2 SG_PIN_LEFT_IN2_DEFAULT
#endif
#ifndef SG_PIN_RIGHT_IN1
#define SG_PIN_RIGHT_IN1 SG_PIN_RIGHT_IN1_DEFAULT
#endif
#ifndef SG_PIN_RIGHT_IN2
#define SG_PIN_RIGHT_IN2 SG_PIN_RIGHT_IN2_DEFAULT
#endif
#ifndef SG_PIN_BRIDGE_ENABLE
#define SG_PIN_BRIDGE_ENABLE SG_PIN_BRIDGE_ENABLE_DEFAULT
#endif
#ifndef SG_PIN_LEFT_ENC_A
#define SG_PIN_LEFT_ENC_A SG_PIN_LEFT_ENC_A_DEFAULT
#endif
#ifndef SG_PIN_LEFT_ENC_B
#define SG_PIN_LEFT_ENC_B SG_PIN_LEFT_ENC_B_DEFAULT
#endif
#ifndef SG_PIN_RIGHT_ENC_A
#define SG_PIN_RIGHT_ENC_A SG_PIN_RIGHT_ENC_A_DEFAULT
#endif
#ifndef SG_PIN_RIGHT_ENC_B
#define SG_PIN_RIGHT_ENC_B SG_PIN_RIGHT_ENC_B_DEFAULT
#endif
#ifndef SG_PIN_LEFT_SDA
#define SG_PIN_LEFT_SDA SG_PIN_LEFT_SDA_DEFAULT
#endif
#ifndef SG_PIN_LEFT_SCL
#define SG_PIN_LEFT_SCL SG_PIN_LEFT_SCL_DEFAULT
#endif
#ifndef SG_PIN_RIGHT_SDA
#define SG_PIN_RIGHT_SDA SG_PIN_RIGHT_SDA_DEFAULT
#endif
#ifndef SG_PIN_RIGHT_SCL
#define SG_PIN_RIGHT_SCL SG_PIN_RIGHT_SCL_DEFAULT
#endif
#ifndef SG_PIN_UART_TX
#define SG_PIN_UART_TX SG_PIN_UART_TX_DEFAULT
#endif
#ifndef SG_PIN_UART_RX
#define SG_PIN_UART_RX SG_PIN_UART_RX_DEFAULT
#endif
#ifndef SG_SERIAL_USB_JTAG
#define SG_SERIAL_USB_JTAG SG_SERIAL_USB_JTAG_DEFAULT
#endif

// Encoder counts per leg revolution after 4x quadrature decoding
// (encoder lines x 4 x gear ratio). Example: 7-line motor encoder x 4 x 150:1 = 4200.
#ifndef SG_ENCODER_COUNTS_PER_REV
#define SG_ENCODER_COUNTS_PER_REV 4200
#endif
// 0 = PCNT quadrature encoders, 1 = AS5600 magnetic encoders on I2C.
#ifndef SG_ENCODER_AS5600
#define SG_ENCODER_AS5600 0
#endif
// 0 = IN1/IN2 bridge (DRV8833, TB6612 with PWM on IN), 1 = PWM + DIR bridge.
#ifndef SG_BRIDGE_PWM_DIR
#define SG_BRIDGE_PWM_DIR 0
#endif
// ESP-NOW channel; every module and the coordinator must agree.
#ifndef SG_RADIO_CHANNEL
#define SG_RADIO_CHANNEL 1
#endif
