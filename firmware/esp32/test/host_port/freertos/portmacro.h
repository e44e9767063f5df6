/*
 * Host stand-in for the FreeRTOS port layer (portmacro.h) of ESP-IDF's RISC-V
 * port. It is the one ESP-IDF header the glue's host tests cannot take from the
 * real tree: the real one reads CPU registers with inline RISC-V assembly,
 * spins on hardware spinlocks and pulls in newlib's reentrancy structures.
 *
 * Everything the glue and the real FreeRTOS/ESP-IDF headers use from the port
 * is declared here with the same types as on the chip (32-bit ticks, int base
 * type); critical sections and yields are plain function calls that
 * fake_idf.cpp implements, because a single-threaded test has nothing to lock.
 * Written for syncgraph's host tests, not taken from ESP-IDF.
 */
#pragma once

#include <limits.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>

#include "esp_attr.h"
#include "esp_heap_caps.h"
#include "esp_system.h"
#include "esp_timer.h"
#include "freertos/FreeRTOSConfig.h"
#include "sdkconfig.h"

#ifdef __cplusplus
extern "C" {
#endif

#define portCHAR uint8_t
#define portFLOAT float
#define portDOUBLE double
#define portLONG int32_t
#define portSHORT int16_t
#define portSTACK_TYPE uint8_t
#define portBASE_TYPE int

typedef portSTACK_TYPE StackType_t;
typedef portBASE_TYPE BaseType_t;
typedef unsigned portBASE_TYPE UBaseType_t;
// The chip's build uses 32-bit ticks (configUSE_16_BIT_TICKS is 0 in ESP-IDF).
typedef uint32_t TickType_t;
#define portMAX_DELAY ((TickType_t)0xffffffffUL)

#define portTASK_FUNCTION_PROTO(fn, arg) void fn(void* arg)
#define portTASK_FUNCTION(fn, arg) void fn(void* arg)

#define portCRITICAL_NESTING_IN_TCB 0
#define portSTACK_GROWTH (-1)
#define portTICK_PERIOD_MS ((TickType_t)(1000 / configTICK_RATE_HZ))
#define portBYTE_ALIGNMENT 16
#define portTICK_TYPE_IS_ATOMIC 1
#define portNOP()

// A host lock word in place of the chip's spinlock_t.
typedef struct {
  uint32_t owner;
  uint32_t count;
} portMUX_TYPE;
#define portMUX_INITIALIZER_UNLOCKED {0, 0}
#define portMUX_INITIALIZE(mux) ((mux)->owner = 0, (mux)->count = 0)

void sg_host_port_enter_critical(portMUX_TYPE* mux);
void sg_host_port_exit_critical(portMUX_TYPE* mux);
void sg_host_port_yield(void);
BaseType_t sg_host_port_in_isr(void);

#define portGET_CORE_ID() ((BaseType_t)0)
#define portDISABLE_INTERRUPTS() ((void)0)
#define portENABLE_INTERRUPTS() ((void)0)
#define portSET_INTERRUPT_MASK_FROM_ISR() 0
#define portCLEAR_INTERRUPT_MASK_FROM_ISR(prev) ((void)(prev))
#define portASSERT_IF_IN_ISR() ((void)0)
#define portCHECK_IF_IN_ISR() sg_host_port_in_isr()
#define portENTER_CRITICAL(mux) sg_host_port_enter_critical(mux)
#define portEXIT_CRITICAL(mux) sg_host_port_exit_critical(mux)
#define portENTER_CRITICAL_ISR(mux) sg_host_port_enter_critical(mux)
#define portEXIT_CRITICAL_ISR(mux) sg_host_port_exit_critical(mux)
#define portENTER_CRITICAL_SAFE(mux) sg_host_port_enter_critical(mux)
#define portEXIT_CRITICAL_SAFE(mux) sg_host_port_exit_critical(mux)
#define portYIELD() sg_host_port_yield()
#define portYIELD_FROM_ISR(...) sg_host_port_yield()
#define portEND_SWITCHING_ISR(switch_required) \
  do {                                         \
    if (switch_required) sg_host_port_yield(); \
  } while (0)
#define portYIELD_WITHIN_API() portYIELD()
#define portSUPPRESS_TICKS_AND_SLEEP(idle) ((void)(idle))
#define portCONFIGURE_TIMER_FOR_RUN_TIME_STATS()
#define portGET_RUN_TIME_COUNTER_VALUE() 0
#define portCLEAN_UP_TCB(tcb) ((void)(tcb))
#define portVALID_LIST_MEM(ptr) true
#define portVALID_TCB_MEM(ptr) true
#define portVALID_STACK_MEM(ptr) true

#ifdef __cplusplus
}
#endif
