// Model of freertos/FreeRTOS.h (ESP-IDF FreeRTOS): the types and macros the glue uses.
#pragma once
#include <stddef.h>
#include <stdint.h>
#include "sdkconfig.h"

typedef uint32_t TickType_t;
typedef int BaseType_t;
typedef unsigned int UBaseType_t;

#define pdFALSE ((BaseType_t)0)
#define pdTRUE ((BaseType_t)1)
#define pdPASS (pdTRUE)
#define portMAX_DELAY ((TickType_t)0xffffffffUL)
#define configTICK_RATE_HZ (CONFIG_FREERTOS_HZ)
#define configMAX_PRIORITIES (25)
#define pdMS_TO_TICKS(xTimeInMs) \
  ((TickType_t)(((TickType_t)(xTimeInMs) * (TickType_t)configTICK_RATE_HZ) / (TickType_t)1000U))
