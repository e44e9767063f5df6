// Both images built from their main files (app_main left out) on the fake
// chip, with the real core: start-up order, the 1 ms module loop, the
// coordinator's serial requests and its tick timer following set_tick.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <new>
#include <vector>

#include "apps.hpp"
#include "fake_idf.hpp"
#include "sg/proto/messages.hpp"
#include "sg/serial_frame.hpp"

using namespace sg::esp;

namespace {

template <class M>
void host_sends(const M& m, uint16_t seq) {
  uint8_t frame[sg::kMaxSerialFrame];
  size_t len = 0;
  REQUIRE(sg::serial_encode_msg(m, seq, frame, sizeof frame, &len) == sg::Status::ok);
  auto& rx = sgfake::world().serial_rx;
  rx.insert(rx.end(), frame, frame + len);
}

struct Reply {
  uint8_t msg_id;
  uint16_t seq;
};

// Decodes everything the device wrote since the last call.
std::vector<Reply> device_replies() {
  static sg::SerialDecoder decoder;
  std::vector<Reply> out;
  auto& tx = sgfake::world().serial_tx;
  for (uint8_t b : tx) {
    sg::SerialDecoder::Frame f{};
    if (decoder.push(b, &f) == sg::Status::ok) out.push_back(Reply{f.msg_id, f.seq});
  }
  tx.clear();
  return out;
}

bool has_reply(const std::vector<Reply>& replies, uint8_t id, uint16_t seq) {
  for (const Reply& r : replies)
    if (r.msg_id == id && r.seq == seq) return true;
  return false;
}

void teardown(ModuleApp& app) {
  delete app.module;
  if (app.pcnt) CHECK(pcnt_encoder_delete(app.pcnt) == ESP_OK);
  if (app.as5600) CHECK(as5600_encoder_delete(app.as5600) == ESP_OK);
  CHECK(pwm_delete(app.pwm) == ESP_OK);
  CHECK(radio_delete(app.radio) == ESP_OK);
  CHECK(serial_delete(app.serial) == ESP_OK);
  CHECK(store_delete(app.store) == ESP_OK);
}

void teardown(CoordinatorApp& app) {
  app.coordinator->~Coordinator();
  ::operator delete(static_cast<void*>(app.coordinator));
  if (app.tick) CHECK(tick_timer_delete(app.tick) == ESP_OK);
  CHECK(radio_delete(app.radio) == ESP_OK);
  CHECK(serial_delete(app.serial) == ESP_OK);
  CHECK(store_delete(app.store) == ESP_OK);
}

}  // namespace

TEST_CASE("module image: NVS before the store, legs at 0 % before the radio, then a quiet loop") {
  sgfake::reset();
  ModuleApp app;
  REQUIRE(module_app_create(&app) == ESP_OK);
  CHECK(sgfake::called_before("nvs_flash_init", "nvs_open"));
  CHECK(sgfake::called_before("mcpwm_timer_start_stop", "esp_wifi_start"));
  CHECK(sgfake::called_before("esp_wifi_set_channel", "esp_now_init"));
  auto& w = sgfake::world();
  REQUIRE(w.cmprs.size() == 2);

  // Unprovisioned: disarmed and silent on the radio however long it runs.
  for (int i = 0; i < 200; ++i) {
    module_app_step(app);
    w.now_us += 1000;
  }
  CHECK(w.sent.empty());
  for (auto& c : w.cmprs) CHECK(c->value == 0);
  CHECK_FALSE(app.module->armed());

  // The host can still talk to it over serial (provisioning path).
  sg::proto::Hello hello{};
  hello.protocol_version = sg::proto::kProtocolVersion;
  hello.fingerprint = sg::proto::kFingerprint;
  host_sends(hello, 11);
  module_app_step(app);
  CHECK(has_reply(device_replies(), sg::proto::Info::kId, 11));
  teardown(app);
}

TEST_CASE("coordinator image: periodic tick timer at the core's period, re-timed by set_tick") {
  sgfake::reset();
  CoordinatorApp app;
  REQUIRE(coordinator_app_create(&app) == ESP_OK);
  sgfake::Task control;
  REQUIRE(coordinator_app_start_ticks(app, reinterpret_cast<TaskHandle_t>(&control)) == ESP_OK);
  auto& w = sgfake::world();
  REQUIRE(w.esp_timers.size() == 1);
  CHECK(w.esp_timers[0]->periodic);
  CHECK(w.esp_timers[0]->period_us == app.coordinator->tick_period_us());
  CHECK(w.esp_timers[0]->period_us == sg::proto::kTickDefaultUs);

  sg::proto::Hello hello{};
  hello.protocol_version = sg::proto::kProtocolVersion;
  hello.fingerprint = sg::proto::kFingerprint;
  host_sends(hello, 1);
  sg::proto::SetTick set_tick{};
  set_tick.period_us = 20000;
  host_sends(set_tick, 2);
  coordinator_app_step(app);
  const auto replies = device_replies();
  CHECK(has_reply(replies, sg::proto::Info::kId, 1));
  CHECK(has_reply(replies, sg::proto::Ack::kId, 2));

  // Run device time forward through a few ticks: the timer follows 20 ms.
  const uint32_t ticks_before = app.coordinator->tick_index();
  for (int i = 0; i < 100; ++i) {
    w.now_us += 1000;
    coordinator_app_step(app);
  }
  CHECK(app.coordinator->tick_period_us() == 20000u);
  CHECK(w.esp_timers[0]->period_us == 20000u);
  CHECK(w.esp_timers[0]->periodic);
  // Whether ticks advance while stopped is the core's business; the glue
  // must at least not run more ticks than the period allows.
  CHECK(app.coordinator->tick_index() - ticks_before <= 100000u / 20000u + 1u);
  teardown(app);
}
