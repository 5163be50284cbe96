#!/usr/bin/env bash
# Resolution of the stones against the prepared bed (issue 4 benchmark): the same quarter box
# (0.3 x 0.175 m, 0.15 m bed, seed 1, the default recipe of scripts/prepare_bed.sh: settle, shake,
# rest) prepared with N pebbles per stone, N = 1 5 10 20. Per N: steps to rest, wall time, time per
# step, bulk and interior porosity, pebble contacts per touching stone pair, and glue bonds per
# bonded stone pair (48 kg/m^3 applied to the prepared bed, spec A11).
#
#   scripts/bench_bed_resolution.sh            results in $OUT/resolution.md and .csv
# Environment: BUILD=build NP=2 NS="1 5 10 20" OUT=/tmp/bench_bed_resolution
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
NP=${NP:-2}
NS=${NS:-"1 5 10 20"}
OUT=${OUT:-/tmp/bench_bed_resolution}
PY=${PY:-/usr/bin/python3}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mkdir -p "$OUT"
echo "N,steps,wall_s,us_per_step,bulk_porosity,interior_porosity,contacts_per_stone_pair,bonds_per_bonded_stone_pair" >"$OUT/resolution.csv"
for n in $NS; do
  d=$OUT/n$n
  rm -rf "$d"
  BUILD=$BUILD bash scripts/prepare_bed.sh "$d" --box 0.3,0.175,0.25 --bed-height 0.15 --spheres "$n" --np "$NP" >"$OUT/prep$n.log" 2>&1
  rest=$(grep "^bed at rest" "$d/settle.log")
  steps=$(sed -n 's/^bed at rest at step \([0-9]*\).*/\1/p' <<<"$rest")
  wall=$(sed -n 's/^done: [0-9]* steps in \([0-9.]*\) s.*/\1/p' "$d/settle.log")
  bulk=$(sed -n 's/.*, porosity \([0-9.]*\); interior.*/\1/p' <<<"$rest")
  interior=$(sed -n 's/.*interior ([^)]*) porosity \([0-9.]*\).*/\1/p' <<<"$rest")
  # M: touching pebble contacts per touching stone pair (postproc/resolution_series.py)
  contacts=$("$PY" -B -c "import sys; sys.path.insert(0, 'postproc'); import resolution_series as r; print(f'{r.bed_m(sys.argv[1]):.3f}')" "$d")
  step=$("$PY" "mpi_tests/regression/checkpoint_tool.py" step "$d/bed.h5")
  "${MPIRUN:-mpirun}" -np "$NP" "$BUILD/ballast_dem" -checkpoint_restart "$d/bed.h5" -box_lo 0,0,0 -box_hi 0.3,0.175,0.28 \
    -contact_kn 5e7 -contact_ks 3.3e7 -time_steps "$step" -bond_model revised -glue_amount 48 -bond_modulus 39e6 \
    -bond_create start -output_dir "$d/glue" -output_snapshots false -checkpoint_at_end false >"$d/glue.log" 2>&1
  bonds=$(sed -n 's/.*stone pairs bonded, \([0-9.e+-]*\) pebble bonds per bonded stone pair.*/\1/p' "$d/glue.log")
  us=$("$PY" -c "print(f'{1e6 * $wall / $steps:.1f}')")
  echo "$n,$steps,$wall,$us,$bulk,$interior,$contacts,${bonds:-nan}" | tee -a "$OUT/resolution.csv"
done
"$PY" - "$OUT/resolution.csv" >"$OUT/resolution.md" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("| pebbles per stone | steps to rest | wall [s] | µs per step | bulk porosity | interior porosity | pebble contacts per touching stone pair | bonds per bonded stone pair (48 kg/m³) |")
print("|---:|---:|---:|---:|---:|---:|---:|---:|")
for r in rows:
    print(f"| {r['N']} | {r['steps']} | {r['wall_s']} | {r['us_per_step']} | {r['bulk_porosity']} | {r['interior_porosity']} | {r['contacts_per_stone_pair']} | {r['bonds_per_bonded_stone_pair']} |")
PY
cat "$OUT/resolution.md"
