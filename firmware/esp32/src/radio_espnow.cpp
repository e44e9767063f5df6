#include "sg_esp/radio_espnow.hpp"

#include <atomic>
#include <cstring>
#include <new>

#include "esp_idf_version.h"
#include "esp_log.h"
#include "esp_now.h"
#include "esp_timer.h"
#include "sg_esp/esp_status.hpp"
#include "sg_esp/frame_ring.hpp"

namespace sg::esp {

struct EspNowRadio final : Radio {
  RadioConfig config{};
  FrameRing<kRadioRxSlots, kRadioMaxFrame> rx;
  FrameRing<kRadioTxSlots, kRadioMaxFrame> tx;
  std::atomic<bool> in_flight{false};
  int64_t sent_at_us = 0;
  std::atomic<uint32_t> rx_frames{0};
  std::atomic<uint32_t> rx_dropped_full{0};
  std::atomic<uint32_t> rx_dropped_oversize{0};
  std::atomic<uint32_t> tx_status_fail{0};
  uint32_t tx_frames = 0;
  uint32_t tx_rejected_full = 0;
  uint32_t tx_send_errors = 0;
  uint32_t tx_timeouts = 0;

  Status send(const uint8_t* frame, size_t len) override {
    if (frame == nullptr || len == 0 || len > kRadioMaxFrame) return Status::bad_length;
    if (!tx.push(frame, len)) {
      ++tx_rejected_full;
      return Status::busy;
    }
    radio_pump(this);
    return Status::ok;
  }

  RadioDriverStats driver_stats() const override {
    RadioDriverStats s;
    s.rx_overflow = rx_dropped_full.load(std::memory_order_relaxed);
    s.rx_oversize = rx_dropped_oversize.load(std::memory_order_relaxed);
    s.tx_dropped = tx_rejected_full + tx_send_errors;
    s.tx_failed = tx_status_fail.load(std::memory_order_relaxed);
    s.tx_timeouts = tx_timeouts;
    return s;
  }

  Status receive(uint8_t* buf, size_t cap, size_t* len) override {
    size_t frame_len = 0;
    const uint8_t* frame = rx.front(&frame_len);
    if (frame == nullptr) return Status::not_found;
    if (frame_len > cap || buf == nullptr || len == nullptr) {
      rx.pop();
      return Status::buffer_too_small;
    }
    std::memcpy(buf, frame, frame_len);
    *len = frame_len;
    rx.pop();
    return Status::ok;
  }
};

namespace {

const char* const kTag = "sg_radio";

// ESP-NOW gives callbacks no user pointer, so the one live radio is found here.
std::atomic<EspNowRadio*> g_radio{nullptr};

const uint8_t kBroadcast[ESP_NOW_ETH_ALEN] = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};

// Wi-Fi task: copy and return. The info struct is only valid during the call.
void on_receive(const esp_now_recv_info_t* info, const uint8_t* data, int len) {
  (void)info;
  EspNowRadio* radio = g_radio.load(std::memory_order_acquire);
  if (radio == nullptr || data == nullptr || len <= 0) return;
  if (static_cast<size_t>(len) > kRadioMaxFrame) {
    radio->rx_dropped_oversize.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (radio->rx.push(data, static_cast<size_t>(len))) {
    radio->rx_frames.fetch_add(1, std::memory_order_relaxed);
  } else {
    radio->rx_dropped_full.fetch_add(1, std::memory_order_relaxed);
  }
}

void note_sent(esp_now_send_status_t status) {
  EspNowRadio* radio = g_radio.load(std::memory_order_acquire);
  if (radio == nullptr) return;
  if (status != ESP_NOW_SEND_SUCCESS) radio->tx_status_fail.fetch_add(1, std::memory_order_relaxed);
  radio->in_flight.store(false, std::memory_order_release);
}

// The send callback's first parameter changed type in ESP-IDF 5.5.0 (from the
// peer's MAC address to a wifi_tx_info_t); the 5.4 form is kept for older trees.
#if ESP_IDF_VERSION >= ESP_IDF_VERSION_VAL(5, 5, 0)
void on_sent(const esp_now_send_info_t* tx_info, esp_now_send_status_t status) {
  (void)tx_info;
  note_sent(status);
}
#else
void on_sent(const uint8_t* mac_addr, esp_now_send_status_t status) {
  (void)mac_addr;
  note_sent(status);
}
#endif

}  // namespace

bool wifi_rate_of(proto::PhyRate rate, wifi_phy_rate_t* wifi_rate, wifi_phy_mode_t* mode) {
  struct Row {
    proto::PhyRate rate;
    wifi_phy_rate_t wifi;
    wifi_phy_mode_t mode;
  };
  static constexpr Row kRows[] = {
      {proto::PhyRate::dsss_1m, WIFI_PHY_RATE_1M_L, WIFI_PHY_MODE_11B},
      {proto::PhyRate::dsss_2m, WIFI_PHY_RATE_2M_L, WIFI_PHY_MODE_11B},
      {proto::PhyRate::dsss_5m5, WIFI_PHY_RATE_5M_L, WIFI_PHY_MODE_11B},
      {proto::PhyRate::dsss_11m, WIFI_PHY_RATE_11M_L, WIFI_PHY_MODE_11B},
      {proto::PhyRate::ofdm_6m, WIFI_PHY_RATE_6M, WIFI_PHY_MODE_11G},
      {proto::PhyRate::ofdm_9m, WIFI_PHY_RATE_9M, WIFI_PHY_MODE_11G},
      {proto::PhyRate::ofdm_12m, WIFI_PHY_RATE_12M, WIFI_PHY_MODE_11G},
      {proto::PhyRate::ofdm_18m, WIFI_PHY_RATE_18M, WIFI_PHY_MODE_11G},
      {proto::PhyRate::ofdm_24m, WIFI_PHY_RATE_24M, WIFI_PHY_MODE_11G},
      {proto::PhyRate::ofdm_36m, WIFI_PHY_RATE_36M, WIFI_PHY_MODE_11G},
      {proto::PhyRate::ofdm_48m, WIFI_PHY_RATE_48M, WIFI_PHY_MODE_11G},
      {proto::PhyRate::ofdm_54m, WIFI_PHY_RATE_54M, WIFI_PHY_MODE_11G},
  };
  for (const Row& r : kRows) {
    if (r.rate != rate) continue;
    *wifi_rate = r.wifi;
    *mode = r.mode;
    return true;
  }
  return false;
}

void radio_pump(RadioHandle radio) {
  if (radio == nullptr) return;
  if (radio->in_flight.load(std::memory_order_acquire)) {
    if (esp_timer_get_time() - radio->sent_at_us < static_cast<int64_t>(radio->config.send_timeout_us)) return;
    ++radio->tx_timeouts;  // callback never came: do not stall the queue forever
    radio->in_flight.store(false, std::memory_order_release);
  }
  size_t len = 0;
  const uint8_t* frame = radio->tx.front(&len);
  if (frame == nullptr) return;
  // Set before sending: the callback may run before esp_now_send returns.
  radio->in_flight.store(true, std::memory_order_release);
  radio->sent_at_us = esp_timer_get_time();
  const esp_err_t err = esp_now_send(kBroadcast, frame, len);
  if (err == ESP_ERR_ESPNOW_NO_MEM) {
    // ESP-NOW's own buffers are full: keep the frame and try on the next pump.
    radio->in_flight.store(false, std::memory_order_release);
    return;
  }
  radio->tx.pop();
  if (err == ESP_OK) {
    ++radio->tx_frames;
  } else {
    (void)log_if_failed(kTag, "esp_now_send(kBroadcast, frame, len)", err);
    ++radio->tx_send_errors;
    radio->in_flight.store(false, std::memory_order_release);
  }
}

esp_err_t radio_create(const RadioConfig& config, RadioHandle* ret) {
  if (ret == nullptr) return ESP_ERR_INVALID_ARG;
  if (g_radio.load() != nullptr) return ESP_ERR_INVALID_STATE;
  esp_now_rate_config_t rate = {};
  if (!wifi_rate_of(config.phy_rate, &rate.rate, &rate.phymode)) {
    ESP_LOGE(kTag, "PHY rate %u is no schema phy_rate value", static_cast<unsigned>(config.phy_rate));
    return ESP_ERR_INVALID_ARG;
  }
  auto* radio = new (std::nothrow) EspNowRadio();
  if (radio == nullptr) return ESP_ERR_NO_MEM;
  radio->config = config;
  g_radio.store(radio, std::memory_order_release);

  esp_err_t err = SG_ESP_CHECKED(kTag, esp_now_init());
  if (err == ESP_OK) err = SG_ESP_CHECKED(kTag, esp_now_register_recv_cb(on_receive));
  if (err == ESP_OK) err = SG_ESP_CHECKED(kTag, esp_now_register_send_cb(on_sent));
  if (err == ESP_OK) {
    esp_now_peer_info_t peer = {};
    std::memcpy(peer.peer_addr, kBroadcast, sizeof kBroadcast);
    peer.channel = 0;  // the channel Wi-Fi is on
    peer.ifidx = WIFI_IF_STA;
    peer.encrypt = false;  // broadcast cannot be encrypted; frames carry SipHash tags
    err = SG_ESP_CHECKED(kTag, esp_now_add_peer(&peer));
  }
  if (err == ESP_OK) err = SG_ESP_CHECKED(kTag, esp_now_set_peer_rate_config(kBroadcast, &rate));
  if (err != ESP_OK) {
    (void)SG_ESP_CHECKED(kTag, esp_now_deinit());
    g_radio.store(nullptr, std::memory_order_release);
    delete radio;
    return err;
  }
  *ret = radio;
  return ESP_OK;
}

esp_err_t radio_delete(RadioHandle radio) {
  if (radio == nullptr || g_radio.load() != radio) return ESP_ERR_INVALID_ARG;
  (void)SG_ESP_CHECKED(kTag, esp_now_unregister_recv_cb());
  (void)SG_ESP_CHECKED(kTag, esp_now_unregister_send_cb());
  const esp_err_t err = SG_ESP_CHECKED(kTag, esp_now_deinit());
  g_radio.store(nullptr, std::memory_order_release);
  delete radio;
  return err;
}

Radio& radio_interface(RadioHandle radio) { return *radio; }

RadioStats radio_stats(RadioHandle radio) {
  RadioStats s{};
  s.rx_frames = radio->rx_frames.load(std::memory_order_relaxed);
  s.rx_dropped_full = radio->rx_dropped_full.load(std::memory_order_relaxed);
  s.rx_dropped_oversize = radio->rx_dropped_oversize.load(std::memory_order_relaxed);
  s.tx_frames = radio->tx_frames;
  s.tx_rejected_full = radio->tx_rejected_full;
  s.tx_send_errors = radio->tx_send_errors;
  s.tx_status_fail = radio->tx_status_fail.load(std::memory_order_relaxed);
  s.tx_timeouts = radio->tx_timeouts;
  return s;
}

}  // namespace sg::esp
