#!/usr/bin/env bash
# Runs every benchmark (benchmarks, not tests); each prints its figures as JSON on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
shopt -s nullglob
ran=0
for b in build/bench/*/sg_*_bench; do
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
