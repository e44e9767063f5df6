#!/usr/bin/env bash
# Runs every benchmark and prints one JSON object per line (benchmarks, not tests).
set -euo pipefail
cd "$(dirname "$0")/.."
shopt -s nullglob
ran=0
for b in build/bench/*/sg_bench_*; do
  [ -x "$b" ] || continue
  "$b"
  ran=$((ran + 1))
done
for p in bench/*/bench_*.py; do
  .venv/bin/python "$p"
  ran=$((ran + 1))
done
if [ "$ran" = 0 ]; then
  echo "no benchmarks found: run make build first" >&2
  exit 1
fi
