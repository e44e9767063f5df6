"""`pio test -e native-offline`: PlatformIO's own doctest runner, with doctest taken from the
system (Debian's doctest-dev) instead of the PlatformIO registry. PlatformIO loads this file
only for environments with ``test_framework = custom``."""

from platformio.test.runners.doctest import DoctestTestRunner


class CustomTestRunner(DoctestTestRunner):
    """The doctest runner, without the registry download of the doctest library."""

    EXTRA_LIB_DEPS = None
