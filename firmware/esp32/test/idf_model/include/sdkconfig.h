// Model of the generated sdkconfig.h: the CONFIG_ values the glue reads.
// The target is chosen per test variant with -DSG_MODEL_TARGET_{ESP32,ESP32S3,ESP32C6}.
#pragma once

#define CONFIG_FREERTOS_HZ 1000
#define CONFIG_ESP_TASK_WDT_TIMEOUT_S 5

#if defined(SG_MODEL_TARGET_ESP32S3)
#define CONFIG_IDF_TARGET_ESP32S3 1
#define CONFIG_IDF_TARGET "esp32s3"
#elif defined(SG_MODEL_TARGET_ESP32C6)
#define CONFIG_IDF_TARGET_ESP32C6 1
#define CONFIG_IDF_TARGET "esp32c6"
#else
#define CONFIG_IDF_TARGET_ESP32 1
#define CONFIG_IDF_TARGET "esp32"
#endif
