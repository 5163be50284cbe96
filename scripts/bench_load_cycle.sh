#!/usr/bin/env bash
# Issue 5 benchmark: the cost of a load cycle of each case on a prepared bed, and the projected
# wall time of 100 cycles.
#   scripts/bench_load_cycle.sh BED_DIR [OUT]
# Environment: NP="2" (rank counts), CASES="conventional glue33 glue48", CYCLES=1 (cycles per run),
#   PARTIAL_STEPS=0: if > 0, stop that many steps after the cycles start (with ramp and hold of 5 ms
#   each) instead of running whole cycles: the rate in the cycles, for slow rank counts; the steps
#   per cycle then come from a whole-cycle run of the same case in OUT, if there is one.
#   SHORT_RAMP=0: if 1, whole-cycle runs too start with a ramp and a hold of 5 ms each (instead of
#   the cases' 50 + 50 ms): the cycle is the same load, reached sooner (scripts/bench_main_job.sh).
#   EXTRA_OPTIONS="": further ballast_dem options of every run (e.g. "-time_safety 0.2"; the box cases' default is 0.4).
# The cycle part is timed from the engine's progress lines (every 10 000 steps, each with the mean
# rate since the run started, so elapsed = steps done / rate): from the first line at or after the
# cycles' start to the last line (scripts/load_cycle_rate.py). Results: OUT/load_cycle.md
# and .csv (case, ranks, steps per cycle, wall per cycle, steps/s, projected 100 cycles).
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
bed=${1:?usage: scripts/bench_load_cycle.sh BED_DIR [OUT]}
out=${2:-/tmp/bench_load_cycle}
NP=${NP:-2}
CASES=${CASES:-"conventional glue33 glue48"}
CYCLES=${CYCLES:-1}
PARTIAL_STEPS=${PARTIAL_STEPS:-0}
SHORT_RAMP=${SHORT_RAMP:-0}
PY=${PY:-/usr/bin/python3}
mkdir -p "$out"
[ -f "$out/load_cycle.csv" ] || echo "case,ranks,mode,steps_in_cycles,wall_in_cycles_s,steps_per_s,steps_per_cycle,wall_per_cycle_s,projected_100_cycles_h" >"$out/load_cycle.csv"
for np in $NP; do
  for c in $CASES; do
    d=$out/${c}_np$np
    rm -rf "$d"
    extra=(-output_progress_every 10000 -output_snapshot_every 0 -checkpoint_every 0 -checkpoint_at_end false ${EXTRA_OPTIONS:-})
    mode=whole
    first=$("$PY" mpi_tests/regression/checkpoint_tool.py step "$bed/bed.h5")
    [ "$SHORT_RAMP" = 1 ] && extra+=(-train_ramp 0.005 -train_hold 0.005)
    if [ "$PARTIAL_STEPS" -gt 0 ]; then
      mode=partial
      # ramp + hold of 10 ms are about 10-15k steps; the bound stops the run inside the first cycle.
      extra+=(-train_ramp 0.005 -train_hold 0.005 -train_stop_at_end false -time_steps $((first + 20000 + PARTIAL_STEPS)))
    fi
    bash scripts/run_case.sh "$c" "$bed" "$d" --np "$np" --cycles "$CYCLES" -- "${extra[@]}" >"$out/${c}_np$np.log" 2>&1
    "$PY" scripts/load_cycle_rate.py "$out/${c}_np$np.log" "$first" "$c" "$np" "$mode" "$CYCLES" "$out/load_cycle.csv"
  done
done
"$PY" scripts/load_cycle_rate.py --markdown "$out/load_cycle.csv" >"$out/load_cycle.md"
cat "$out/load_cycle.md"
