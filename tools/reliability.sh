#!/usr/bin/env bash
# The reliability and security campaign of issue 8, at the issue's full sizes
# (1000 trials, 10^6 frames, 10^8 bytes, 24 h of ticks, 100 seeds ...), and
# reliability-report.md generated from the figures every check measures.
#
#   tools/reliability.sh [--small] [--fuzz SECONDS] [--out FILE]
#     --small        the default-run sizes instead (quick look, same report)
#     --fuzz S       also run the libFuzzer targets S seconds each (tools/fuzz.sh)
#     --out FILE     report path (default reliability-report.md)
#
# Builds in build-rel/ (Release). Exit status 0 only if every check passed,
# every figure met its criterion and no log of the run holds key material.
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
BUILD=$ROOT/build-rel
LOGS=$BUILD/reliability-logs
mkdir -p "$LOGS"
FIG=$LOGS/figures.jsonl
: >"$FIG"
export SG_REL_OUT=$FIG SG_REL_FULL=$FULL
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
  "$PY" -m pytest tests/reliability -q -p no:cacheprovider >"$LOGS/host.log" 2>&1 || { status=1; tail -40 "$LOGS/host.log" >&2; }
if [ "$FULL" = 1 ]; then campaign_args=(--minutes 10); else campaign_args=(--quick); fi
SYNCGRAPH_EMU=$BUILD/sim_harness/syncgraph-emu PATH=$ROOT/.venv/bin:$PATH \
  "$PY" tests/reliability/host_campaign.py --out "$LOGS/host_campaign.json" "${campaign_args[@]}" \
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
        out.write(json.dumps({"check": 10, "what": what,
                              "value": r["executions"], "unit": "runs", "criterion": "> 0, no crash",
                              "pass": r["executions"] > 0, "trials": r["executions"],
                              "variant": "full" if full else "small"}) + "\n")'
fi
t3=$(stamp)

# Check 7: the key must not appear in any log of this run, in hex (any case,
# with or without separators) or base64. Keys used: the core rigs' test key
# and the fuzz harness key.
"$PY" - "$LOGS" "$FIG" "$FULL" <<'PYEOF'
import base64, json, pathlib, re, sys
logs, fig, full = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3] == "1"
keys = [bytes(range(0xA0, 0xB0))]
pats = []
for k in keys:
    for half in (k[:8], k[8:]):
        h = half.hex()
        pats.append(re.compile(re.escape(h), re.I))
        pats.append(re.compile(r"[\s:,-]?".join(re.escape(h[i:i + 2]) for i in range(0, 16, 2)), re.I))
        pats.append(re.compile(r",\s*".join(str(b) for b in half)))  # a printed byte list
    pats.append(re.compile(re.escape(base64.b64encode(k).decode().rstrip("="))))
hits, scanned = 0, 0
for f in sorted(logs.glob("*.log")):
    text = f.read_text(errors="replace")
    scanned += len(text)
    hits += sum(len(p.findall(text)) for p in pats)
with open(fig, "a") as out:
    out.write(json.dumps({"check": 7, "what": "key bytes (hex, separated hex, byte list, base64) in the run's logs",
                          "value": hits, "unit": "matches", "criterion": "0", "pass": hits == 0,
                          "trials": scanned, "variant": "full" if full else "small"}) + "\n")
sys.exit(1 if hits else 0)
PYEOF
[ $? -eq 0 ] || status=1

"$PY" tools/reliability_report.py "$FIG" --out "$OUT" --timing "core=$((t1 - t0))" "host=$((t2 - t1))" "fuzz=$((t3 - t2))" \
  --logs "$LOGS" || status=1
echo "reliability: report written to $OUT"
exit $status
