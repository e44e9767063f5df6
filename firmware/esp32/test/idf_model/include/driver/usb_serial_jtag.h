// Model of driver/usb_serial_jtag.h (esp_driver_usb_serial_jtag); only on chips
// with SOC_USB_SERIAL_JTAG_SUPPORTED.
#pragma once
#include <stddef.h>
#include <stdint.h>
#include "esp_err.h"
#include "freertos/FreeRTOS.h"
#include "soc/soc_caps.h"

#if !SOC_USB_SERIAL_JTAG_SUPPORTED
#error "usb_serial_jtag.h included for a chip without USB-Serial/JTAG"
#endif

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  uint32_t tx_buffer_size;
  uint32_t rx_buffer_size;
} usb_serial_jtag_driver_config_t;

esp_err_t usb_serial_jtag_driver_install(usb_serial_jtag_driver_config_t* usb_serial_jtag_config);
int usb_serial_jtag_read_bytes(void* buf, uint32_t length, TickType_t ticks_to_wait);
int usb_serial_jtag_write_bytes(const void* src, size_t size, TickType_t ticks_to_wait);

#ifdef __cplusplus
}
#endif
