// Compiled twice by the host test build against the real ESP-IDF headers:
// once passing a uart_port_t (must compile) and once, with
// SG_PASS_INT_AS_UART_PORT, passing a plain int where the driver wants a
// uart_port_t (must not compile: in ESP-IDF it is an enum, and C++ does not
// convert an int to an enum implicitly). The glue once stored the port as an
// int; only the real declaration turns that into a build error.
#include "driver/uart.h"

esp_err_t sg_delete_console_uart();

esp_err_t sg_delete_console_uart() {
#if SG_PASS_INT_AS_UART_PORT
  int port = 0;
#else
  uart_port_t port = UART_NUM_0;
#endif
  return uart_driver_delete(port);
}
