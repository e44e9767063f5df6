#!/usr/bin/env bash
# Cross-compiles every firmware-core source for the ESP32-C6's RISC-V core
# (the flags ESP-IDF uses) with no C library at all, then proves that the
# objects need nothing beyond memcpy/memset/memmove and the compiler's own
# soft-float/libgcc helpers (rv32imac has no FPU). Prints sizes as JSON.
#
# Usage: tools/cross_check.sh            (exit 1 on any failure)
# Env:   SG_CROSS_CXX (default riscv64-unknown-elf-g++)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cxx=${SG_CROSS_CXX:-riscv64-unknown-elf-g++}
prefix=${cxx%g++}
nm_tool=${prefix}nm
size_tool=${prefix}size
flags=(-march=rv32imac_zicsr_zifencei -mabi=ilp32 -ffreestanding -fno-exceptions -fno-rtti -Os -std=c++17
       -ffp-contract=off -Wall -Wextra -Werror)

if ! command -v "$cxx" >/dev/null; then
  echo "cross_check: $cxx not found (Debian package gcc-riscv64-unknown-elf)" >&2
  exit 1
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Debian's bare-metal g++ ships no C++ library headers. The core includes only
# <cstdint>/<cstddef> (and possibly <cstring> for mem*), so map those onto the
# compiler's freestanding C headers; anything else fails to compile here.
mkdir -p "$work/shim"
cat >"$work/shim/cstdint" <<'H'
#pragma once
#include <stdint.h>
namespace std {
using ::int8_t; using ::int16_t; using ::int32_t; using ::int64_t;
using ::uint8_t; using ::uint16_t; using ::uint32_t; using ::uint64_t;
using ::intptr_t; using ::uintptr_t; using ::intmax_t; using ::uintmax_t;
}
H
cat >"$work/shim/cstddef" <<'H'
#pragma once
#include <stddef.h>
namespace std { using ::size_t; using ::ptrdiff_t; using nullptr_t = decltype(nullptr); }
H
cat >"$work/shim/cstring" <<'H'
#pragma once
#include <stddef.h>
extern "C" {
void* memcpy(void*, const void*, size_t);
void* memset(void*, int, size_t);
void* memmove(void*, const void*, size_t);
int memcmp(const void*, const void*, size_t);  // declared so the rest compiles; the symbol check refuses it
}
namespace std { using ::memcpy; using ::memset; using ::memmove; using ::memcmp; }
H

# Objects may reference these and nothing else.
allowed="memcpy memset memmove
__addsf3 __subsf3 __mulsf3 __divsf3 __negsf2
__eqsf2 __nesf2 __ltsf2 __lesf2 __gtsf2 __gesf2 __unordsf2
__fixsfsi __fixunssfsi __fixsfdi __fixunssfdi __floatsisf __floatunsisf __floatdisf __floatundisf
__extendsfdf2 __truncdfsf2
__adddf3 __subdf3 __muldf3 __divdf3 __eqdf2 __nedf2 __ltdf2 __ledf2 __gtdf2 __gedf2 __unorddf2
__fixdfsi __fixunsdfsi __floatsidf __floatunsidf
__udivdi3 __umoddi3 __divdi3 __moddi3 __muldi3 __ashldi3 __ashrdi3 __lshrdi3
__clzsi2 __ctzsi2 __popcountsi2 __bswapsi2 __bswapdi2"

mapfile -t sources < <(cd "$root" && find firmware/core/src -name '*.cpp' | sort)
fail=0
objs=()
for src in "${sources[@]}"; do
  obj="$work/$(echo "$src" | tr '/' '_').o"
  if ! "$cxx" "${flags[@]}" -I"$work/shim" -I"$root/firmware/core/include" -c "$root/$src" -o "$obj" 2>"$work/err"; then
    echo "cross_check: $src does not compile freestanding:" >&2
    cat "$work/err" >&2
    fail=1
    continue
  fi
  objs+=("$obj")
done
[ "$fail" -eq 0 ] || exit 1

# Link all objects into one relocatable: what is still undefined must come
# from outside the core.
"${prefix}ld" -m elf32lriscv -r -o "$work/core.o" "${objs[@]}"
undef=$("$nm_tool" -u "$work/core.o" | awk '{print $NF}' | sort -u)
for sym in $undef; do
  if ! grep -qw -- "$sym" <<<"$allowed"; then
    owner=$(for o in "${objs[@]}"; do "$nm_tool" -u "$o" | awk '{print $NF}' | grep -qx -- "$sym" && basename "$o"; done | tr '\n' ' ' || true)
    echo "cross_check: the core needs undefined symbol '$sym' (from: $owner)" >&2
    fail=1
  fi
done
# The integer law's per-tick file must not call a single soft-float helper:
# on the FPU-less C6 that is what makes it cheap.
fixed_obj="$work/firmware_core_src_law_fixed.cpp.o"
if [ -f "$fixed_obj" ]; then
  float_calls=$("$nm_tool" -u "$fixed_obj" | awk '{print $NF}' | grep -E '^__.*(sf|df)[0-9]?$|^__float|^__fix' | tr '\n' ' ' || true)
  if [ -n "$float_calls" ]; then
    echo "cross_check: law_fixed.cpp calls soft-float helpers: $float_calls" >&2
    fail=1
  fi
else
  echo "cross_check: firmware/core/src/law_fixed.cpp was not compiled" >&2
  fail=1
fi
# (sizes are still printed below; the exit status reports the failure)

# sizeof the device objects on the 32-bit target, for every chip profile of
# sg/capacity.hpp: a probe whose arrays have exactly those sizes, read back
# from the symbol table. The probe also asserts each chip's budget, so a core
# object that outgrows a chip fails here at compile time.
cat >"$work/probe.cpp" <<'C'
#include "sg/coordinator.hpp"
#include "sg/module.hpp"
static_assert(sg::capacity::kActive.coordinator_budget_bytes == 0 ||
                  sizeof(sg::Coordinator) <= sg::capacity::kActive.coordinator_budget_bytes,
              "the coordinator object outgrows this chip's budget (sg/capacity.hpp)");
static_assert(sg::capacity::kActive.module_budget_bytes == 0 ||
                  sizeof(sg::Module) <= sg::capacity::kActive.module_budget_bytes,
              "the module object outgrows this chip's budget (sg/capacity.hpp)");
extern "C" {
char sg_sizeof_coordinator[sizeof(sg::Coordinator)];
char sg_sizeof_module[sizeof(sg::Module)];
char sg_sizeof_graph_table[sizeof(sg::GraphTable)];
char sg_sizeof_table_blob[sizeof(sg::TableBlob)];
char sg_sizeof_learner[sizeof(sg::Learner)];
char sg_max_edges[sg::kMaxEdges];
char sg_coordinator_budget[sg::capacity::kActive.coordinator_budget_bytes + 1];
}
C
profiles="full:SG_CAPACITY_FULL esp32:SG_CAPACITY_ESP32 esp32s3:SG_CAPACITY_ESP32S3 esp32c6:SG_CAPACITY_ESP32C6"
chips_json=""
for entry in $profiles; do
  chip=${entry%%:*}; macro=${entry#*:}
  if ! "$cxx" "${flags[@]}" -DSG_CAPACITY_PROFILE="$macro" -I"$work/shim" -I"$root/firmware/core/include" \
       -c "$work/probe.cpp" -o "$work/probe-$chip.o" 2>"$work/err"; then
    echo "cross_check: capacity profile $chip:" >&2
    cat "$work/err" >&2
    fail=1
    continue
  fi
  sizeof_of() { printf '%d' "0x$("$nm_tool" -S "$work/probe-$chip.o" | awk -v s="$1" '$NF == s {print $2}')"; }
  budget=$(( $(sizeof_of sg_coordinator_budget) - 1 ))
  chips_json+="${chips_json:+,
}    \"$chip\": {\"max_edges\": $(sizeof_of sg_max_edges), \"sizeof_coordinator_bytes\": $(sizeof_of sg_sizeof_coordinator), \"coordinator_budget_bytes\": $budget, \"sizeof_module_bytes\": $(sizeof_of sg_sizeof_module), \"sizeof_graph_table_bytes\": $(sizeof_of sg_sizeof_graph_table), \"sizeof_table_blob_bytes\": $(sizeof_of sg_sizeof_table_blob), \"sizeof_learner_bytes\": $(sizeof_of sg_sizeof_learner)}"
done

undef=$(echo $undef)
read -r text data bss < <("$size_tool" -t "${objs[@]}" | tail -1 | awk '{print $1, $2, $3}')
cat <<JSON
{
  "ok": $([ "$fail" -eq 0 ] && echo true || echo false),
  "target": "rv32imac_zicsr_zifencei/ilp32 freestanding -Os",
  "compiler": "$("$cxx" --version | head -1)",
  "objects": ${#objs[@]},
  "text_bytes": $text,
  "data_bytes": $data,
  "bss_bytes": $bss,
  "undefined_symbols": "$(echo "$undef" | sed 's/ *$//')",
  "chips": {
$chips_json
  }
}
JSON
exit "$fail"
