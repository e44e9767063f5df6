/*
 * Host stand-in for newlib's <machine/endian.h>, which ESP-IDF's lwIP/esp_netif
 * headers include for BYTE_ORDER. glibc has the same macros in <endian.h>.
 */
#pragma once

#include <endian.h>
