# The ESP32 glue (firmware/esp32/src): drivers implementing the core's hal.
# REQUIRES names the driver components explicitly (ESP-IDF >= 5.3 split them
# out of `driver`, and 6.0 no longer re-exports them from it).
set(SG_ESP32_DIR ${CMAKE_CURRENT_LIST_DIR}/../..)
file(GLOB SG_ESP32_SRCS ${SG_ESP32_DIR}/src/*.cpp)
set(SG_ESP32_REQUIRES
  sg_core esp_driver_mcpwm esp_driver_pcnt esp_driver_i2c esp_driver_gpio esp_driver_uart
  esp_wifi esp_timer nvs_flash esp_event esp_netif)
if(NOT IDF_TARGET STREQUAL "esp32")
  list(APPEND SG_ESP32_REQUIRES esp_driver_usb_serial_jtag)  # S3, C6: native USB port
endif()
idf_component_register(SRCS ${SG_ESP32_SRCS} INCLUDE_DIRS ${SG_ESP32_DIR}/include REQUIRES ${SG_ESP32_REQUIRES})
