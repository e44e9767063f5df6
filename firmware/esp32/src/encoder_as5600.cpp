#include "sg_esp/encoder_as5600.hpp"

#include <new>

#include "driver/i2c_master.h"
#include "sg_esp/angle_math.hpp"
#include "sg_esp/esp_status.hpp"

namespace sg::esp {
namespace {

const char* const kTag = "sg_as5600";

struct LegSensor {
  i2c_master_bus_handle_t bus = nullptr;
  i2c_master_dev_handle_t dev = nullptr;
  uint16_t zero_raw = 0;
  bool invert = false;
};

}  // namespace

struct As5600Encoder final : EncoderInput {
  LegSensor legs[2]{};
  int timeout_ms = 2;

  Status read_angle(Side side, float* angle_rad) override {
    const auto index = static_cast<unsigned>(side);
    if (index > 1 || angle_rad == nullptr) return Status::bad_field;
    const LegSensor& leg = legs[index];
    const uint8_t reg = kAs5600RawAngleHigh;
    uint8_t bytes[2] = {0, 0};
    const esp_err_t err =
        SG_ESP_CHECKED(kTag, i2c_master_transmit_receive(leg.dev, &reg, 1, bytes, sizeof bytes, timeout_ms));
    if (err != ESP_OK) return to_status(err);
    const uint16_t raw = as5600_raw_angle(bytes[0], bytes[1]);
    const auto delta = static_cast<int32_t>(raw) - static_cast<int32_t>(leg.zero_raw);
    const uint32_t pos = wrap_add(0, leg.invert ? -delta : delta, kAs5600Counts);
    *angle_rad = counts_to_rad(pos, kAs5600Counts);
    return Status::ok;
  }
};

namespace {

esp_err_t build_leg(const As5600EncoderConfig& config, const As5600LegConfig& pins, LegSensor& leg) {
  leg.zero_raw = static_cast<uint16_t>(pins.zero_raw % kAs5600Counts);
  leg.invert = pins.invert;

  i2c_master_bus_config_t bus_config = {};
  bus_config.i2c_port = pins.i2c_port;
  bus_config.sda_io_num = static_cast<gpio_num_t>(pins.sda_gpio);
  bus_config.scl_io_num = static_cast<gpio_num_t>(pins.scl_gpio);
  bus_config.clk_source = I2C_CLK_SRC_DEFAULT;
  bus_config.glitch_ignore_cnt = 7;
  bus_config.flags.enable_internal_pullup = config.internal_pullups;
  SG_ESP_RETURN_ON_ERROR(kTag, i2c_new_master_bus(&bus_config, &leg.bus));

  i2c_device_config_t dev_config = {};
  dev_config.dev_addr_length = I2C_ADDR_BIT_LEN_7;
  dev_config.device_address = kAs5600Address;
  dev_config.scl_speed_hz = config.scl_speed_hz;
  return SG_ESP_CHECKED(kTag, i2c_master_bus_add_device(leg.bus, &dev_config, &leg.dev));
}

void release(As5600Encoder& encoder) {
  for (LegSensor& leg : encoder.legs) {
    if (leg.dev != nullptr) (void)SG_ESP_CHECKED(kTag, i2c_master_bus_rm_device(leg.dev));
    if (leg.bus != nullptr) (void)SG_ESP_CHECKED(kTag, i2c_del_master_bus(leg.bus));
    leg = LegSensor{};
  }
}

bool leg_valid(const As5600LegConfig& leg) { return leg.i2c_port >= 0 && leg.sda_gpio >= 0 && leg.scl_gpio >= 0; }

}  // namespace

esp_err_t as5600_encoder_create(const As5600EncoderConfig& config, As5600EncoderHandle* ret) {
  if (ret == nullptr || !leg_valid(config.left) || !leg_valid(config.right) ||
      config.left.i2c_port == config.right.i2c_port || config.scl_speed_hz == 0) {
    return ESP_ERR_INVALID_ARG;
  }
  auto* encoder = new (std::nothrow) As5600Encoder();
  if (encoder == nullptr) return ESP_ERR_NO_MEM;
  encoder->timeout_ms = config.timeout_ms;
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

esp_err_t as5600_encoder_delete(As5600EncoderHandle encoder) {
  if (encoder == nullptr) return ESP_ERR_INVALID_ARG;
  release(*encoder);
  delete encoder;
  return ESP_OK;
}

EncoderInput& as5600_encoder_input(As5600EncoderHandle encoder) { return *encoder; }

}  // namespace sg::esp
