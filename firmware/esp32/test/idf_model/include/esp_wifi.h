// Model of esp_wifi.h and esp_wifi_types_generic.h: station-mode start-up for ESP-NOW.
#pragma once
#include <stdbool.h>
#include <stdint.h>
#include "esp_err.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { WIFI_MODE_NULL = 0, WIFI_MODE_STA, WIFI_MODE_AP, WIFI_MODE_APSTA } wifi_mode_t;
typedef enum { WIFI_IF_STA = 0, WIFI_IF_AP = 1 } wifi_interface_t;
typedef enum { WIFI_STORAGE_FLASH, WIFI_STORAGE_RAM } wifi_storage_t;
typedef enum { WIFI_SECOND_CHAN_NONE = 0, WIFI_SECOND_CHAN_ABOVE, WIFI_SECOND_CHAN_BELOW } wifi_second_chan_t;
typedef enum { WIFI_PS_NONE, WIFI_PS_MIN_MODEM, WIFI_PS_MAX_MODEM } wifi_ps_type_t;
typedef enum { WIFI_PHY_RATE_1M_L = 0x00 } wifi_phy_rate_t;
typedef enum { WIFI_SEND_SUCCESS = 0, WIFI_SEND_FAIL } wifi_tx_status_t;

typedef struct {
  signed rssi : 8;
} wifi_pkt_rx_ctrl_t;

typedef struct {
  int magic;  // the real struct has ~30 fields filled by WIFI_INIT_CONFIG_DEFAULT()
} wifi_init_config_t;
#define WIFI_INIT_CONFIG_MAGIC 0x1F2F3F4F
#define WIFI_INIT_CONFIG_DEFAULT() {.magic = WIFI_INIT_CONFIG_MAGIC}

// ESP-IDF 5.5 added this (esp_now_send_info_t is a typedef of it).
typedef struct {
  uint8_t* des_addr;
  uint8_t* src_addr;
  wifi_interface_t ifidx;
  uint8_t* data;
  uint8_t data_len;
  wifi_phy_rate_t rate;
  wifi_tx_status_t tx_status;
} wifi_tx_info_t;

esp_err_t esp_wifi_init(const wifi_init_config_t* config);
esp_err_t esp_wifi_set_storage(wifi_storage_t storage);
esp_err_t esp_wifi_set_mode(wifi_mode_t mode);
esp_err_t esp_wifi_start(void);
esp_err_t esp_wifi_set_channel(uint8_t primary, wifi_second_chan_t second);
esp_err_t esp_wifi_set_ps(wifi_ps_type_t type);

#ifdef __cplusplus
}
#endif
