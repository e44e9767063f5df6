"""The float-flag rule of tools/idf_core_check.py on ESP-IDF-like command lines:
it must accept the core's flags and reject every way of losing them."""
import sys

sys.path.insert(0, sys.argv[1])
from idf_core_check import float_flag_problem  # noqa: E402

base = ["riscv32-esp-elf-g++", "-O2", "-std=gnu++2b", "-c", "law.cpp"]
cases = [
    (base + ["-ffp-contract=off"], None),
    (base + ["-ffp-contract=off", "-fno-fast-math"], None),
    (base, "not set"),
    (base + ["-ffp-contract=fast"], "fast"),
    (base + ["-ffp-contract=off", "-ffp-contract=fast"], "fast"),   # the last one wins in GCC
    (base + ["-ffp-contract=off", "-ffast-math"], "-ffast-math"),
    (base + ["-ffp-contract=off", "-Ofast"], "-Ofast"),
]
failures = 0
for args, want in cases:
    got = float_flag_problem(args)
    ok = got is None if want is None else (got is not None and want in got)
    if not ok:
        failures += 1
        print(f"FAIL {args[5:]}: got {got!r}, want {'accepted' if want is None else want!r}")
print(f"{len(cases) - failures} of {len(cases)} float-flag cases as expected")
sys.exit(1 if failures else 0)
