#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ and runs
# each for SECONDS seconds; fails on any crash, leak, sanitizer report or
# broken harness invariant.
#
#   tools/fuzz.sh SECONDS [TARGET...]     e.g. tools/fuzz.sh 20, tools/fuzz.sh 60 radio_open
#
# Adding a target = one line in TARGETS below: "<name> <harness source under
# tests/fuzz>". Seeds are read from tests/fuzz/corpus/<name>/ when it exists.
# FUZZ_SEED (default 1) fixes libFuzzer's random seed so a CI run can be
# repeated exactly; FUZZ_SEED=0 lets libFuzzer pick one (wider exploration).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

TARGETS=(
  "serial_frame fuzz_serial_frame.cpp"
  "radio_open fuzz_radio_open.cpp"
  "graph_table fuzz_graph_table.cpp"
  "dispatch fuzz_dispatch.cpp"
  "distributed fuzz_distributed.cpp"
)

SECS=${1:-20}
shift || true
OUT=$ROOT/build-fuzz
CXX=${FUZZ_CXX:-$(command -v clang++ || command -v clang++-14 || true)}
[ -n "$CXX" ] || { echo "fuzz.sh: clang++ not found (Debian: clang, libclang-rt-14-dev)" >&2; exit 1; }
SAN=(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
CXXFLAGS=(-std=c++17 -g -O1 -Wall -Wextra -Werror -I"$ROOT/firmware/core/include" -I"$ROOT/tests/fuzz" "${SAN[@]}")
mkdir -p "$OUT/obj" "$OUT/artifacts"

# The core library, instrumented for coverage, rebuilt only where sources changed.
objs=()
for src in firmware/core/src/*.cpp firmware/core/src/proto/*.cpp; do
  obj="$OUT/obj/$(echo "${src#firmware/core/src/}" | tr / _).o"
  objs+=("$obj")
  if [ ! -f "$obj" ] || [ "$src" -nt "$obj" ] || [ -n "$(find firmware/core/include -newer "$obj" -name '*.hpp' -print -quit)" ]; then
    "$CXX" "${CXXFLAGS[@]}" -fsanitize=fuzzer-no-link -c "$src" -o "$obj"
  fi
done
rm -f "$OUT/libsg_core_fuzz.a"
ar rcs "$OUT/libsg_core_fuzz.a" "${objs[@]}"

selected=("$@")
summary=()
status=0
for entry in "${TARGETS[@]}"; do
  read -r name src <<<"$entry"
  if [ ${#selected[@]} -gt 0 ] && [[ ! " ${selected[*]} " =~ " $name " ]]; then continue; fi
  bin="$OUT/fuzz_$name"
  "$CXX" "${CXXFLAGS[@]}" -fsanitize=fuzzer "tests/fuzz/$src" "$OUT/libsg_core_fuzz.a" -o "$bin"
  corpus="$OUT/corpus/$name"
  mkdir -p "$corpus"
  seeds=()
  [ -d "tests/fuzz/corpus/$name" ] && seeds=("tests/fuzz/corpus/$name")
  log="$OUT/$name.log"
  echo "fuzz $name for ${SECS}s"
  if "$bin" -max_total_time="$SECS" -seed="${FUZZ_SEED:-1}" -print_final_stats=1 -timeout=10 -rss_limit_mb=1024 \
      -artifact_prefix="$OUT/artifacts/$name-" "$corpus" "${seeds[@]}" >"$log" 2>&1; then
    execs=$(grep -m1 'stat::number_of_executed_units' "$log" | awk '{print $2}')
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | awk '{print $2}')
    summary+=("{\"target\": \"$name\", \"seconds\": $SECS, \"executions\": ${execs:-0}, \"coverage\": ${cov:-0}}")
  else
    echo "fuzz $name FAILED; last lines of $log:" >&2
    tail -40 "$log" >&2
    status=1
  fi
done
printf '%s\n' "${summary[@]}"
exit $status
