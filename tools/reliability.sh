#!/usr/bin/env bash
# The reliability and security campaign at its full sizes (1000 trials, 10^6
# frames, 10^8 bytes, 24 h of ticks, 100 seeds ...), and reliability-report.md
# generated from the figures every test measures. Each figure names its test;
# tools/reliability_report.py files the tests under the report's numbered checks.
#
#   tools/reliability.sh [--small] [--fuzz SECONDS] [--out FILE]
#     --small        the default-run sizes instead (quick look, same report)
#     --fuzz S       also run the libFuzzer targets S seconds each (tools/fuzz.sh)
#     --out FILE     report path (default reliability-report.md)
#
# Builds in build-rel/ (Release). Everything the run writes goes under
# build-rel/ (logs, test temporaries, Python caches, Hypothesis examples),
# build-fuzz/ (tools/fuzz.sh) and the --out report; the run checks that itself.
# Exit status 0 only if every check passed, every figure met its criterion,
# no file the run wrote holds key material and nothing was written elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
FULL=1
FUZZ=0
OUT=reliability-report.md
while [ $# -gt 0 ]; do
  case "$1" in
    --small) FULL=0 ;;
    --fuzz) FUZZ=$2; shift ;;
    --out) OUT=$2; shift ;;
    *) echo "reliability.sh: unknown argument $1" >&2; exit 2 ;;
  esac
  shift
done
case "$OUT" in /*) ;; *) OUT=$ROOT/$OUT ;; esac
BUILD=$ROOT/build-rel
LOGS=$BUILD/reliability-logs
RUNTMP=$BUILD/reliability-tmp
rm -rf "$RUNTMP"
mkdir -p "$LOGS" "$RUNTMP/tmp"
STAMP=$RUNTMP/started
: >"$STAMP"
FIG=$LOGS/figures.jsonl
: >"$FIG"
export SG_REL_OUT=$FIG SG_REL_FULL=$FULL
# Temporary files, bytecode and Hypothesis' example database would otherwise land
# in /tmp and in the source tree; here they stay where the key scan reads them.
export TMPDIR=$RUNTMP/tmp PYTHONPYCACHEPREFIX=$BUILD/pycache HYPOTHESIS_STORAGE_DIRECTORY=$BUILD/hypothesis
PY=$ROOT/.venv/bin/python
status=0
stamp() { date +%s; }

echo "reliability: building in $BUILD"
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD" -j2 --target sg_reliability_tests sg_core_tests syncgraph-emu >"$LOGS/build.log" 2>&1 \
  || { tail -30 "$LOGS/build.log" >&2; exit 1; }

t0=$(stamp)
echo "reliability: core checks (SG_REL_FULL=$FULL)"
"$BUILD/tests/reliability/sg_reliability_tests" >"$LOGS/core.log" 2>&1 || { status=1; tail -40 "$LOGS/core.log" >&2; }
"$BUILD/tests/core/sg_core_tests" >"$LOGS/core_unit.log" 2>&1 || { status=1; tail -20 "$LOGS/core_unit.log" >&2; }
t1=$(stamp)
echo "reliability: host checks"
SYNCGRAPH_EMU=$BUILD/sim_harness/syncgraph-emu PATH=$ROOT/.venv/bin:$PATH \
  "$PY" -m pytest tests/reliability -q -p no:cacheprovider --basetemp="$RUNTMP/pytest" >"$LOGS/host.log" 2>&1 \
  || { status=1; tail -40 "$LOGS/host.log" >&2; }
if [ "$FULL" = 1 ]; then campaign_args=(--minutes 10); else campaign_args=(--quick); fi
SYNCGRAPH_EMU=$BUILD/sim_harness/syncgraph-emu PATH=$ROOT/.venv/bin:$PATH \
  "$PY" tests/reliability/host_campaign.py --out "$LOGS/host_campaign.json" --work "$RUNTMP/campaign" "${campaign_args[@]}" \
  >"$LOGS/host_campaign.log" 2>&1 || { status=1; tail -20 "$LOGS/host_campaign.log" >&2; }
[ -f "$LOGS/host_campaign.json" ] && "$PY" tools/host_figures.py "$LOGS/host_campaign.json" "$FIG"
t2=$(stamp)
if [ "$FUZZ" != 0 ]; then
  echo "reliability: fuzzing ${FUZZ}s per target"
  bash tools/fuzz.sh "$FUZZ" >"$LOGS/fuzz.log" 2>&1 || status=1
  grep '^{"target"' "$LOGS/fuzz.log" | "$PY" -c '
import json, sys, os
full = os.environ.get("SG_REL_FULL") == "1"
with open(os.environ["SG_REL_OUT"], "a") as out:
    for line in sys.stdin:
        r = json.loads(line)
        what = "libFuzzer %s: executions in %s s, no crash" % (r["target"], r["seconds"])
        out.write(json.dumps({"test": "tools/fuzz.sh", "what": what,
                              "value": r["executions"], "unit": "runs", "criterion": "> 0, no crash",
                              "pass": r["executions"] > 0, "trials": r["executions"],
                              "variant": "full" if full else "small"}) + "\n")'
fi
t3=$(stamp)

# The key scan: no key the tests use may appear in any file the run wrote (logs, sglog,
# CSV, JSON, reports, test temporaries), in any common spelling (tools/key_scan.py).
variant=small; [ "$FULL" = 1 ] && variant=full
"$PY" tools/key_scan.py "$LOGS" "$RUNTMP" --figures "$FIG" --variant "$variant" >"$LOGS/key_scan.json" \
  || { status=1; cat "$LOGS/key_scan.json" >&2; }

# The run's own hygiene: files written since it started anywhere but ignored build
# folders (build*/) and the report. .git is git's; the report is written below.
stray=$(find "$ROOT" \( -path "$ROOT/.git" -o -path "$ROOT/build*" \) -prune -o -type f -newer "$STAMP" \
  ! -path "$OUT" -print)
n_stray=$(printf '%s' "$stray" | grep -c . || true)
[ "$n_stray" = 0 ] || { status=1; printf 'reliability: files written outside build folders:\n%s\n' "$stray" >&2; }
echo "{\"test\": \"tools/reliability.sh: files written outside the build folders\", \"what\": \"files the run wrote outside build*/ and the report\", \"value\": $n_stray, \"unit\": \"files\", \"criterion\": \"0\", \"pass\": $([ "$n_stray" = 0 ] && echo true || echo false), \"trials\": 1, \"variant\": \"$variant\"}" >>"$FIG"

"$PY" tools/reliability_report.py "$FIG" --out "$OUT" --timing "core=$((t1 - t0))" "host=$((t2 - t1))" "fuzz=$((t3 - t2))" \
  --logs "$LOGS" || status=1
"$PY" tools/key_scan.py "$OUT" --keys-from "$RUNTMP" >>"$LOGS/key_scan.json" || { status=1; echo "reliability: key material in $OUT" >&2; }
echo "reliability: report written to $OUT"
exit $status
