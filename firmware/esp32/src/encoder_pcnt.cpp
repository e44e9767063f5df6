#include "sg_esp/encoder_pcnt.hpp"

#include <new>

#include "driver/gpio.h"
#include "driver/pulse_cnt.h"
#include "sg_esp/angle_math.hpp"
#include "sg_esp/esp_status.hpp"

namespace sg::esp {
namespace {

const char* const kTag = "sg_pcnt";

struct LegCounter {
  pcnt_unit_handle_t unit = nullptr;
  pcnt_channel_handle_t chan_a = nullptr;
  pcnt_channel_handle_t chan_b = nullptr;
  uint32_t counts_per_rev = 1;
  bool invert = false;
  int32_t last_count = 0;  // last value of the driver's accumulated count
  uint32_t position = 0;   // counts modulo counts_per_rev
  bool enabled = false;
};

}  // namespace

struct PcntEncoder final : EncoderInput {
  LegCounter legs[2]{};

  Status read_angle(Side side, float* angle_rad) override {
    const auto index = static_cast<unsigned>(side);
    if (index > 1 || angle_rad == nullptr) return Status::bad_field;
    LegCounter& leg = legs[index];
    int count = 0;
    const esp_err_t err = SG_ESP_CHECKED(kTag, pcnt_unit_get_count(leg.unit, &count));
    if (err != ESP_OK) return to_status(err);
    // Modular difference: correct across the 32-bit wrap of the accumulator.
    const auto delta = static_cast<int32_t>(static_cast<uint32_t>(count) - static_cast<uint32_t>(leg.last_count));
    leg.last_count = static_cast<int32_t>(count);
    leg.position = wrap_add(leg.position, leg.invert ? -delta : delta, leg.counts_per_rev);
    *angle_rad = counts_to_rad(leg.position, leg.counts_per_rev);
    return Status::ok;
  }
};

namespace {

esp_err_t new_channel(pcnt_unit_handle_t unit, int edge_gpio, int level_gpio, bool a_phase,
                      pcnt_channel_handle_t* ret) {
  pcnt_chan_config_t chan_config = {};
  chan_config.edge_gpio_num = edge_gpio;
  chan_config.level_gpio_num = level_gpio;
  SG_ESP_RETURN_ON_ERROR(kTag, pcnt_new_channel(unit, &chan_config, ret));
  // 4x decoding: both edges of both phases count; the other phase's level
  // decides the sign. A and B use mirrored edge actions.
  const pcnt_channel_edge_action_t rising = a_phase ? PCNT_CHANNEL_EDGE_ACTION_DECREASE : PCNT_CHANNEL_EDGE_ACTION_INCREASE;
  const pcnt_channel_edge_action_t falling = a_phase ? PCNT_CHANNEL_EDGE_ACTION_INCREASE : PCNT_CHANNEL_EDGE_ACTION_DECREASE;
  SG_ESP_RETURN_ON_ERROR(kTag, pcnt_channel_set_edge_action(*ret, rising, falling));
  return SG_ESP_CHECKED(kTag, pcnt_channel_set_level_action(*ret, PCNT_CHANNEL_LEVEL_ACTION_KEEP,
                                                            PCNT_CHANNEL_LEVEL_ACTION_INVERSE));
}

esp_err_t build_leg(const PcntEncoderConfig& config, const PcntLegConfig& pins, LegCounter& leg) {
  leg.counts_per_rev = pins.counts_per_rev;
  leg.invert = pins.invert;

  pcnt_unit_config_t unit_config = {};
  unit_config.low_limit = -config.count_limit;
  unit_config.high_limit = config.count_limit;
  unit_config.flags.accum_count = 1;  // the driver adds each limit crossing to its accumulator
  SG_ESP_RETURN_ON_ERROR(kTag, pcnt_new_unit(&unit_config, &leg.unit));

  pcnt_glitch_filter_config_t filter = {};
  filter.max_glitch_ns = config.glitch_ns;
  SG_ESP_RETURN_ON_ERROR(kTag, pcnt_unit_set_glitch_filter(leg.unit, &filter));

  esp_err_t err = new_channel(leg.unit, pins.a_gpio, pins.b_gpio, true, &leg.chan_a);
  if (err != ESP_OK) return err;
  err = new_channel(leg.unit, pins.b_gpio, pins.a_gpio, false, &leg.chan_b);
  if (err != ESP_OK) return err;
  if (config.internal_pullups) {
    SG_ESP_RETURN_ON_ERROR(kTag, gpio_set_pull_mode(static_cast<gpio_num_t>(pins.a_gpio), GPIO_PULLUP_ONLY));
    SG_ESP_RETURN_ON_ERROR(kTag, gpio_set_pull_mode(static_cast<gpio_num_t>(pins.b_gpio), GPIO_PULLUP_ONLY));
  }

  // Watch points on both limits are what makes accum_count see overflows.
  SG_ESP_RETURN_ON_ERROR(kTag, pcnt_unit_add_watch_point(leg.unit, config.count_limit));
  SG_ESP_RETURN_ON_ERROR(kTag, pcnt_unit_add_watch_point(leg.unit, -config.count_limit));

  SG_ESP_RETURN_ON_ERROR(kTag, pcnt_unit_enable(leg.unit));
  leg.enabled = true;
  // Clearing after adding watch points makes them effective (and zeroes the accumulator).
  SG_ESP_RETURN_ON_ERROR(kTag, pcnt_unit_clear_count(leg.unit));
  return SG_ESP_CHECKED(kTag, pcnt_unit_start(leg.unit));
}

void release(PcntEncoder& encoder) {
  for (LegCounter& leg : encoder.legs) {
    if (leg.enabled) {
      (void)SG_ESP_CHECKED(kTag, pcnt_unit_stop(leg.unit));
      (void)SG_ESP_CHECKED(kTag, pcnt_unit_disable(leg.unit));
    }
    if (leg.chan_b != nullptr) (void)SG_ESP_CHECKED(kTag, pcnt_del_channel(leg.chan_b));
    if (leg.chan_a != nullptr) (void)SG_ESP_CHECKED(kTag, pcnt_del_channel(leg.chan_a));
    if (leg.unit != nullptr) (void)SG_ESP_CHECKED(kTag, pcnt_del_unit(leg.unit));
    leg = LegCounter{};
  }
}

bool leg_valid(const PcntLegConfig& leg) { return leg.a_gpio >= 0 && leg.b_gpio >= 0 && leg.counts_per_rev > 0; }

}  // namespace

esp_err_t pcnt_encoder_create(const PcntEncoderConfig& config, PcntEncoderHandle* ret) {
  if (ret == nullptr || !leg_valid(config.left) || !leg_valid(config.right) || config.count_limit <= 0 ||
      config.count_limit > 32767) {
    return ESP_ERR_INVALID_ARG;
  }
  auto* encoder = new (std::nothrow) PcntEncoder();
  if (encoder == nullptr) return ESP_ERR_NO_MEM;
  esp_err_t err = build_leg(config, config.left, encoder->legs[0]);
  if (err == ESP_OK) err = build_leg(config, config.right, encoder->legs[1]);
  if (err != ESP_OK) {
    release(*encoder);
    delete encoder;
    return err;
  }
  *ret = encoder;
  return ESP_OK;
}

esp_err_t pcnt_encoder_delete(PcntEncoderHandle encoder) {
  if (encoder == nullptr) return ESP_ERR_INVALID_ARG;
  release(*encoder);
  delete encoder;
  return ESP_OK;
}

EncoderInput& pcnt_encoder_input(PcntEncoderHandle encoder) { return *encoder; }

}  // namespace sg::esp
