#!/usr/bin/env bash
# The ESP32 images against the REAL ESP-IDF (target esp32c6), offline:
#  1. the ESP-IDF check harness: ESP-IDF's own CMake configure of the module
#     and coordinator images (sdkconfig.h by kconfgen from our sdkconfig.defaults
#     + sdkconfig.defaults.esp32c6) and every firmware/esp32 source compiled with
#     the command ESP-IDF generated for it;
#  2. every firmware/core/src source (the sg_core component) compiled with its
#     ESP-IDF command too, and that command must keep -ffp-contract=off and no
#     fast-math (the core's host/chip bit-identical promise).
#
# Usage: tools/idf_check.sh                 check; exit 1 on any failure
#        tools/idf_check.sh --export DIR    also write the real sdkconfig.h and the
#                                           glue's ESP-IDF include dirs to DIR (the
#                                           host test build uses them)
# ESP-IDF tree: $IDF_PATH when set, else the snapshot the harness carries.
# Harness: $SG_IDF_HARNESS, else ../shared/esp-idf beside the repository (CI
# puts a copy of shared/ next to its clone). Without one: a SKIP line, or a
# failure when CI=true (a CI run must not pass without the real-SDK check).
# Exit: 0 ok (or skipped locally), 1 check failed, 3 harness missing.
set -uo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export_dir=
if [ "${1:-}" = "--export" ]; then
  export_dir=${2:?usage: tools/idf_check.sh --export DIR}
  mkdir -p "$export_dir" && export_dir=$(cd "$export_dir" && pwd)
elif [ $# -gt 0 ]; then
  echo "usage: tools/idf_check.sh [--export DIR]" >&2
  exit 2
fi

harness=${SG_IDF_HARNESS:-$repo/../shared/esp-idf}
if [ ! -f "$harness/check.sh" ]; then
  why="no ESP-IDF check harness at $harness (set SG_IDF_HARNESS to the folder holding check.sh)"
  [ -n "${IDF_PATH:-}" ] && why+="; IDF_PATH=$IDF_PATH alone is not enough, the harness drives the check"
  if [ "${CI:-}" = "true" ]; then
    echo "idf_check: FAIL: $why" >&2
    echo "real ESP-IDF check: FAILED, nothing checked (CI needs the harness)"
  else
    echo "idf_check: SKIP: $why"
  fi
  # A local skip still tells --export callers that nothing was exported.
  if [ -n "$export_dir" ] || [ "${CI:-}" = "true" ]; then exit 3; fi
  exit 0
fi
harness=$(cd "$harness" && pwd)

# Keep the harness's work dir: the core pass and --export read it. Removed at
# the end unless the caller asked to keep it.
keep_requested=${SG_KEEP_WORK:-}
out=$(mktemp)
err=$(mktemp)
trap 'rm -f "$out" "$err"' EXIT
SG_KEEP_WORK=1 bash "$harness/check.sh" "$repo" >"$out" 2>"$err"
harness_rc=$?
work=$(sed -n 's/^check.sh: work dir \(.*\) (kept)$/\1/p' "$err" | tail -1)
if [ -n "$keep_requested" ]; then cat "$err" >&2; else grep -v '^check.sh: work dir ' "$err" >&2; fi
harness_line=$(tail -1 "$out")
sed '$d' "$out"
cleanup_work() { [ -z "$keep_requested" ] && [ -n "$work" ] && rm -rf "$work"; }

# The harness's last line: "esp32c6, real ESP-IDF v5.5.3: configure ...; N of M sources compile".
target=${harness_line%%,*}
version=$(sed -n 's/^[^,]*, real ESP-IDF \([^:]*\):.*/\1/p' <<<"$harness_line")
rest=${harness_line#*: }
if [ -z "$work" ] || [ -z "$version" ]; then
  echo "idf_check: the harness did not run (exit $harness_rc): $harness_line" >&2
  cleanup_work
  exit 1
fi

fail=0
[ "$harness_rc" = 0 ] || fail=1
images=()
for img in module coordinator; do
  [ -f "$work/build-$img/compile_commands.json" ] && images+=("$img")
done

core_summary="core not checked (no image configured)"
if [ ${#images[@]} -gt 0 ]; then
  echo "== compiling firmware/core sources (sg_core component) with the IDF-generated compile commands"
  # The harness's stand-in compiler finds the C/C++ library headers through
  # these (check.sh sets them for its own pass; a real toolchain ignores them).
  export SG_NEWLIB_INC=${SG_NEWLIB_INC:-$harness/newlib-esp32/include}
  if [ -z "${SG_CXX_INC:-}" ]; then
    cxx=$(ls -d /usr/include/newlib/c++/*/ 2>/dev/null | sort -V | tail -1)
    export SG_CXX_INC=${cxx%/}
  fi
  core_out=$(python3 "$repo/tools/idf_core_check.py" "$work" "${images[@]}")
  core_rc=$?
  grep -v '^CORE ' <<<"$core_out"
  read -r _ core_ok core_flags core_total < <(grep '^CORE ' <<<"$core_out") || { core_ok=0; core_flags=0; core_total=0; }
  [ "$core_rc" = 0 ] || fail=1
  core_summary="core $core_ok of $core_total compile"
  [ "$core_flags" = "$core_total" ] && core_summary+=" with -ffp-contract=off" ||
    core_summary+=", $((core_total - core_flags)) lack -ffp-contract=off"
fi

if [ -n "$export_dir" ]; then
  if [ -f "$work/build-module/compile_commands.json" ]; then
    python3 "$repo/tools/idf_host_flags.py" "$work" module "$export_dir" || fail=1
  else
    echo "idf_check: module image did not configure; nothing exported" >&2
    fail=1
  fi
fi

cleanup_work
echo "real ESP-IDF $version $target: $rest; $core_summary"
exit $fail
