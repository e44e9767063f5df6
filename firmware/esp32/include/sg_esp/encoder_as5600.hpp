// sg::EncoderInput from two AS5600 12-bit magnetic encoders over the new
// i2c_master driver. The AS5600 address (0x36) is fixed, so each leg has its
// own I2C bus. The angle is absolute: RAW_ANGLE minus a stored zero.
#pragma once

#include <cstdint>

#include "esp_err.h"
#include "sg/hal.hpp"

namespace sg::esp {

inline constexpr uint8_t kAs5600Address = 0x36;
inline constexpr uint8_t kAs5600RawAngleHigh = 0x0C;  // 0x0C: bits 11..8, 0x0D: bits 7..0
inline constexpr uint32_t kAs5600Counts = 4096;

struct As5600LegConfig {
  int i2c_port;     ///< I2C controller, e.g. 0 and 1
  int sda_gpio;
  int scl_gpio;
  uint16_t zero_raw;  ///< raw reading (0..4095) that means angle 0
  bool invert;        ///< magnet under a mirror-mounted leg
};

struct As5600EncoderConfig {
  As5600LegConfig left{};
  As5600LegConfig right{};
  uint32_t scl_speed_hz = 400000;
  int timeout_ms = 2;             ///< per read; a 2-byte read at 400 kHz takes ~0.1 ms
  bool internal_pullups = true;   ///< weak (~45 kOhm): fit 4.7 kOhm externally for long wires
};

struct As5600Encoder;
using As5600EncoderHandle = As5600Encoder*;

esp_err_t as5600_encoder_create(const As5600EncoderConfig& config, As5600EncoderHandle* ret);
esp_err_t as5600_encoder_delete(As5600EncoderHandle encoder);
EncoderInput& as5600_encoder_input(As5600EncoderHandle encoder);

/// Decodes the two RAW_ANGLE bytes (upper nibble of the first is reserved).
inline uint16_t as5600_raw_angle(uint8_t high, uint8_t low) {
  return static_cast<uint16_t>(((high & 0x0Fu) << 8) | low);
}

}  // namespace sg::esp
