// Model of soc/soc_caps.h: only the capabilities the glue tests with #if.
#pragma once
#include "sdkconfig.h"

#define SOC_MCPWM_SUPPORTED 1
#define SOC_PCNT_SUPPORTED 1
#define SOC_WIFI_SUPPORTED 1

#if CONFIG_IDF_TARGET_ESP32
#define SOC_CPU_CORES_NUM 2
#define SOC_PCNT_UNITS_PER_GROUP 8
#elif CONFIG_IDF_TARGET_ESP32S3
#define SOC_CPU_CORES_NUM 2
#define SOC_PCNT_UNITS_PER_GROUP 4
#define SOC_USB_SERIAL_JTAG_SUPPORTED 1
#elif CONFIG_IDF_TARGET_ESP32C6
#define SOC_CPU_CORES_NUM 1
#define SOC_PCNT_UNITS_PER_GROUP 4
#define SOC_USB_SERIAL_JTAG_SUPPORTED 1
#endif
