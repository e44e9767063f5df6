/*
 * Host stand-in for newlib's <reent.h>. On the chip ESP-IDF builds FreeRTOS
 * with newlib's per-task reentrancy block; FreeRTOS.h names that struct in the
 * task control block. The host runs on glibc, which has no such struct, so the
 * tests get an empty one: no test creates a real FreeRTOS task.
 */
#pragma once

struct _reent {
  int unused;
};
