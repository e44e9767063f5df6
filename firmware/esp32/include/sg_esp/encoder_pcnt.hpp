// sg::EncoderInput from two quadrature encoders on PCNT units (4x decoding).
//
// The hardware counter is 16-bit signed. With accum_count and watch points on
// both limits the driver folds every overflow into a 32-bit count; this glue
// then takes differences of that count modulo 2^32 and keeps the position
// modulo counts_per_rev, so it stays right for any number of overflows,
// including the 32-bit wrap. The angle is relative to the power-on position.
#pragma once

#include <cstdint>

#include "esp_err.h"
#include "sg/hal.hpp"

namespace sg::esp {

struct PcntLegConfig {
  int a_gpio;                ///< phase A
  int b_gpio;                ///< phase B
  uint32_t counts_per_rev;   ///< counts per leg revolution after 4x decoding
  bool invert;               ///< count the other way (mirror-mounted leg)
};

struct PcntEncoderConfig {
  PcntLegConfig left{};
  PcntLegConfig right{};
  uint32_t glitch_ns = 1000;  ///< pulses shorter than this are ignored (max ~12700 on ESP32)
  int count_limit = 30000;    ///< hardware counter limit (+/-), within 1..32767
  /// Turn on the internal pull-ups of the four inputs. ESP-IDF 5.x's PCNT
  /// driver does this itself, 6.0 no longer does, so we do it explicitly.
  /// Must be false for ESP32 GPIO 34-39, which have no pull-ups at all
  /// (fit external 4.7-10 kOhm pull-ups there).
  bool internal_pullups = true;
};

struct PcntEncoder;
using PcntEncoderHandle = PcntEncoder*;

esp_err_t pcnt_encoder_create(const PcntEncoderConfig& config, PcntEncoderHandle* ret);
esp_err_t pcnt_encoder_delete(PcntEncoderHandle encoder);
EncoderInput& pcnt_encoder_input(PcntEncoderHandle encoder);

}  // namespace sg::esp
