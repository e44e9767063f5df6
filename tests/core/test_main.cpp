// The doctest runner of the core's tests. Under `pio test` (PlatformIO
// defines PIO_UNIT_TESTING) PlatformIO reads doctest's report of every test
// case and decides pass/fail itself, so it needs successes reported and the
// exit code left to it; everywhere else doctest's own main is used.
#ifdef PIO_UNIT_TESTING
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

int main(int argc, char** argv) {
  doctest::Context context;
  context.setOption("success", true);
  context.setOption("no-exitcode", true);
  context.applyCommandLine(argc, argv);
  return context.run();
}
#else
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>
#endif
