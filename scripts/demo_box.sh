#!/usr/bin/env bash
# The README demo: a reduced glued ballast box under the train load, about 1.5 minutes on 2 cores (90 s measured, 2026-12-22).
#   scripts/demo_box.sh [OUT]     (default out; BUILD, MPIRUN as for the scripts it calls)
# A quarter of the paper's box (0.3 x 0.175 x 0.25 m, about 250 full-size stones of 10 pebbles),
# a sleeper of half the paper's width and height (0.15 x 0.175 x 0.1 m, 5.75 kg) with 0.15 m of
# ballast under it, prepared as the full box is (settle, shake, rest); then the 48 kg/m^3 case of
# inputs/box/ with the train load scaled to the sleeper's bottom area (x 0.25: the same pressure),
# a shorter ramp and hold (20 + 30 ms), and 2 cycles; then the per-cycle analysis and its figures.
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out}
rm -rf "$out/demo_bed" "$out/demo"
bash scripts/prepare_bed.sh "$out/demo_bed" --box 0.3,0.175,0.25 --sleeper --sleeper-size 0.15,0.1 --depth-under 0.15 \
  --sleeper-mass 5.75 --seat-force 56.4
# Its progress table every 5 s (step, time, dt, wall time, steps/s, ETA, cycle, settlement, ...).
bash scripts/run_case.sh glue48 "$out/demo_bed" "$out/demo" --cycles 2 --scale 0.25 -- -train_ramp 0.02 -train_hold 0.03
/usr/bin/python3 postproc/cycle_analysis.py "$out/demo" --label "demo: reduced box, glue 48 kg/m3"
/usr/bin/python3 postproc/plot_energy.py "$out/demo/series.h5" "$out/demo/analysis/energy_budget.png"
echo "demo output: $out/demo_bed (prepared bed: bed.h5, bed.txt), $out/demo (series.h5, snapshots, checkpoint.h5),"
echo "             $out/demo/analysis (cycles.md, cycles.csv, energy_series.png, shares.png, contacts.png,
             settlement.png, energy_budget.png)"
