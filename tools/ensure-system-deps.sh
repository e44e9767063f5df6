#!/usr/bin/env bash
# Makes sure the Debian packages the build and tests need are present.
# As root it installs what is missing; otherwise it names the command to run.
set -euo pipefail
need=()
[ -f /usr/include/doctest/doctest.h ] || need+=(doctest-dev)
command -v clang++ >/dev/null || need+=(clang)
ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1 || need+=(libclang-rt-14-dev)
command -v riscv64-unknown-elf-g++ >/dev/null || need+=(gcc-riscv64-unknown-elf)
command -v qemu-riscv32 >/dev/null || need+=(qemu-user)  # runs the rv32 instruction-count benchmark
command -v chromedriver >/dev/null || need+=(chromium chromium-driver)  # the live web view's browser test
[ ${#need[@]} -eq 0 ] && exit 0
if [ "$(id -u)" = 0 ]; then
  echo "installing Debian packages: ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
else
  echo "missing Debian packages: ${need[*]}" >&2
  echo "install them once with: sudo apt-get install ${need[*]}" >&2
  exit 1
fi
