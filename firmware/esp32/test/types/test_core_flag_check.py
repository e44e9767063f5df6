"""tools/idf_core_check.py on ESP-IDF-like inputs: the float-flag rule must
accept the core's flags and reject every way of losing them, and a core source
that no compile command covers (the component does not register it) fails."""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

tools = Path(sys.argv[1])
sys.path.insert(0, str(tools))
from idf_core_check import float_flag_problem  # noqa: E402

failures = 0


def expect(ok, what):
    global failures
    if not ok:
        failures += 1
        print("FAIL " + what)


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
for args, want in cases:
    got = float_flag_problem(args)
    ok = got is None if want is None else (got is not None and want in got)
    expect(ok, f"{args[5:]}: got {got!r}, want {'accepted' if want is None else want!r}")

# A work dir as the ESP-IDF check leaves it: two core sources, one registered.
with tempfile.TemporaryDirectory() as tmp:
    work = Path(tmp)
    src = work / "firmware" / "core" / "src"
    (src / "sub").mkdir(parents=True)
    (src / "law.cpp").write_text("float f(float a, float b, float c) { return a * b + c; }\n")
    (src / "sub" / "new_part.cpp").write_text("int g() { return 1; }\n")
    build = work / "build-module"
    build.mkdir()
    law = src / "law.cpp"
    build.joinpath("compile_commands.json").write_text(json.dumps([{
        "directory": str(build), "file": str(law),
        "command": f"c++ -ffp-contract=off -c {law} -o law.o"}]))
    r = subprocess.run([sys.executable, str(tools / "idf_core_check.py"), str(work), "module"],
                       capture_output=True, text=True)
    expect(r.returncode == 1, f"an unregistered source must fail the check (exit {r.returncode})")
    expect("ok   firmware/core/src/law.cpp" in r.stdout, "the registered source compiles:\n" + r.stdout + r.stderr)
    expect("FAIL firmware/core/src/sub/new_part.cpp" in r.stdout and "does not register" in r.stdout,
           "the unregistered source is named:\n" + r.stdout)
    expect("CORE 1 1 2" in r.stdout, "summary counts 1 of 2:\n" + r.stdout)

print(f"core check: {'all cases as expected' if not failures else f'{failures} failures'}")
sys.exit(1 if failures else 0)
