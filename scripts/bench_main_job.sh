#!/usr/bin/env bash
# Issue 18: the main job's benchmark — the paper's full glued box under the train load.
#   scripts/bench_main_job.sh [BED_DIR] [OUT]      (defaults out/full_bed, /tmp/bench_main_job)
# 1. The bed: reused if BED_DIR/bed.h5 exists, else prepared there with the defaults
#    (scripts/prepare_bed.sh BED_DIR --sleeper: the paper's box, 2021 stones of 10 pebbles, 2 ranks),
#    its wall time in BED_DIR/bed.txt.
# 2. For each rank count (NP, default "1 2") and case (CASES, default "conventional glue33 glue48"),
#    one whole train cycle after a 5 ms ramp and a 5 ms hold (scripts/bench_load_cycle.sh with
#    SHORT_RAMP=1), timed inside the cycle from the engine's progress lines.
# Prints (and writes OUT/load_cycle.md, .csv) per case and rank count: steps/s inside the cycle,
# steps per cycle and the projected wall time of 100 cycles; then the 2-rank speed-up per case.
# Environment: BUILD (default build), MPIRUN, NP, CASES, EXTRA_OPTIONS (engine options of every run, e.g.
# "-time_safety 0.2" for the spec's default; the box cases run at 0.4, inputs/box/load_case.opts).
# About 2 x 3 whole cycles: on this 2-core machine 10-20 minutes (docs/benchmarks.md).
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
bed=${1:-out/full_bed}
out=${2:-/tmp/bench_main_job}
NP=${NP:-"1 2"}
CASES=${CASES:-"conventional glue33 glue48"}
PY=${PY:-/usr/bin/python3}
if [ ! -f "$bed/bed.h5" ]; then
  echo "bench_main_job.sh: preparing the full box in $bed"
  bash scripts/prepare_bed.sh "$bed" --sleeper || exit 1
fi
grep -E "^bed at rest|^sleeper bottom|^wall time|^settled" "$bed/bed.txt" || true
rm -f "$out/load_cycle.csv"
for np in $NP; do
  NP=$np CASES=$CASES SHORT_RAMP=1 bash scripts/bench_load_cycle.sh "$bed" "$out" >/dev/null
done
"$PY" scripts/load_cycle_rate.py --markdown "$out/load_cycle.csv" | tee "$out/load_cycle.md"
"$PY" - "$out/load_cycle.csv" <<'PY' | tee -a "$out/load_cycle.md"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
for case in dict.fromkeys(r["case"] for r in rows):
    rate = {r["ranks"]: float(r["steps_per_s"]) for r in rows if r["case"] == case}
    if "1" in rate and "2" in rate:
        print(f"{case}: 2 ranks / 1 rank = {rate['2'] / rate['1']:.2f}x (steps/s in the cycle)")
PY
