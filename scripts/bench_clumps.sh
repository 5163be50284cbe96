#!/usr/bin/env bash
# Cost of the stone resolution (issue 4): the same box of stones (same templates' meshes, same
# gradation and seed) filled with N pebbles per stone, N = 1 5 10 20 by default, dropped from the
# random insertion for STEPS steps at a fixed time step on NP ranks. Prints wall time of the time loop,
# steps/s, stone-steps/s and pebble-steps/s per N, and the contacts at the end; runs are interleaved
# over REPS repetitions (medians in the summary).
#
#   scripts/bench_clumps.sh [REPS]      (default 2)
# Environment: BUILD=build NP=2 STEPS=20000 NS="1 5 10 20" BOX=0.3,0.175,0.25 HEIGHT=0.15 OUT=/tmp/bench_clumps
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${1:-2}
BUILD=${BUILD:-build}
NP=${NP:-2}
STEPS=${STEPS:-20000}
NS=${NS:-"1 5 10 20"}
BOX=${BOX:-0.3,0.175,0.35}
HEIGHT=${HEIGHT:-0.15}
OUT=${OUT:-/tmp/bench_clumps}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mkdir -p "$OUT"
IFS=, read -r bx by bz <<<"$BOX"
for n in $NS; do
  "$BUILD/ballast_templates" --out "$OUT/t$n" --cubic 3 --long 1 --flat 1 --seed 1 --spheres "$n" >/dev/null
  "$BUILD/ballast_bed" --template-dir "$OUT/t$n" --bed-height "$HEIGHT" --box-hi "$BOX" --seed 1 --out "$OUT/stones$n.txt" >"$OUT/bed$n.log"
done
echo "N,rep,loop_s,steps_per_s,stones,pebbles,stone_steps_per_s,pebble_steps_per_s,pair_contacts" >"$OUT/runs.csv"
for rep in $(seq 1 "$REPS"); do
  for n in $NS; do
    log=$OUT/log.$n.$rep
    mpirun -np "$NP" "$BUILD/ballast_dem" -input_stones "$OUT/stones$n.txt" -box_lo 0,0,0 -box_hi "$bx,$by,$bz" \
      -contact_kn 5e7 -contact_ks 3.3e7 -contact_friction 0.5 -contact_damping_ratio 0.15 -time_dt 5e-7 -time_steps "$STEPS" \
      -output_dir "$OUT/out$n" -output_series_every 100000 -output_snapshots false -checkpoint_at_end false >"$log" 2>&1
    loop=$(sed -n 's/^done: [0-9]* steps in \([0-9.]*\) s.*/\1/p' "$log")
    stones=$(sed -n 's/^done: .*s\/s), \([0-9]*\) bodies.*/\1/p' "$log")
    pebbles=$(grep -o '[0-9]* pebbles' "$OUT/bed$n.log" | head -1 | cut -d' ' -f1)
    pairs=$(sed -n 's/^ *contacts \([0-9]*\) pair.*/\1/p' "$log")
    awk -v n="$n" -v r="$rep" -v l="$loop" -v st="$STEPS" -v b="$stones" -v p="$pebbles" -v c="$pairs" \
      'BEGIN{printf "%s,%s,%s,%.1f,%s,%s,%.4g,%.4g,%s\n", n, r, l, st/l, b, p, st*b/l, st*p/l, c}' >>"$OUT/runs.csv"
  done
done
python3 - "$OUT/runs.csv" <<'EOF'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
by = {}
for r in rows: by.setdefault(int(r["N"]), []).append(r)
base = None
print("| pebbles per stone | stones | pebbles | loop [s] (median) | steps/s | Mstone-steps/s | Mpebble-steps/s | cost vs N=1 | pair contacts |")
print("|---|---|---|---|---|---|---|---|---|")
for n in sorted(by):
    rs = by[n]
    loop = statistics.median(float(r["loop_s"]) for r in rs)
    if base is None: base = loop
    r0 = rs[0]
    st = int(r0["stones"])
    steps = float(r0["steps_per_s"]) * float(r0["loop_s"])
    print(f"| {n} | {r0['stones']} | {r0['pebbles']} | {loop:.2f} | {steps/loop:.0f} | {steps*st/loop/1e6:.3f} | "
          f"{steps*int(r0['pebbles'])/loop/1e6:.3f} | {loop/base:.2f}x | {r0['pair_contacts']} |")
EOF
