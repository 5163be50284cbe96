#!/usr/bin/env bash
# Cost of the glue (issue 3), in paired runs on this machine, interleaved, alternating order:
#  A. "no glue, no bond work": the unglued S1 and S2 scenes (inputs/bench/) with this build against a
#     baseline build (BASE_BIN, e.g. the commit before bonds existed), 1 rank.
#  B. the settled S2 packing bonded with 48 kg/m^3 (revised model, E* = 39 MPa, created at step 0)
#     against the same scene unglued, on 1 and 2 ranks, with -log_view of every run.
# Time per step comes from the time loop alone ("done: N steps in X s"), set-up excluded.
#
#   BASE_BIN=/path/to/old/ballast_dem scripts/bench_bonds.sh [REPS]   (default 3; A is skipped without BASE_BIN)
# Environment: BUILD=build  OUT=docs/bench/<date>-bonds  S1_STEPS=10000  S2_STEPS=2000
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${1:-3}
BUILD=${BUILD:-build}
BIN=$(readlink -f "$BUILD/ballast_dem")
BASE_BIN=${BASE_BIN:-}
OUT=${OUT:-docs/bench/$(date -u +%Y%m%d)-bonds}
S1_STEPS=${S1_STEPS:-10000}
S2_STEPS=${S2_STEPS:-2000}
mkdir -p "$OUT/logs"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
work=$(mktemp -d -p "${TMPDIR:-/tmp}")
CSV=$OUT/runs.csv
echo "part,case,binary,np,rep,steps,loop_s,s_per_step" > "$CSV"
{
  echo "# commit $(git rev-parse --short HEAD); baseline: ${BASE_BIN:-none}"
  echo "# cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores"
} > "$OUT/versions.txt"

# one <part> <case> <label> <binary> <np> <rep> <steps> <args...>
one() {
  local part=$1 name=$2 label=$3 bin=$4 np=$5 rep=$6 steps=$7
  shift 7
  local log="$OUT/logs/${part}_${name}_${label}_np${np}_r${rep}.txt"
  mpirun -np "$np" --oversubscribe "$bin" "$@" -time_steps "$steps" -output_dir "$work/$name$np" \
    -output_final_dump "$work/$name$np/dump.txt" -log_view >"$log" 2>&1
  local loop
  loop=$(sed -n 's/^done: [0-9]* steps in \([0-9.]*\) s.*/\1/p' "$log")
  echo "$part,$name,$label,$np,$rep,$steps,$loop,$(awk -v l="$loop" -v s="$steps" 'BEGIN{printf "%.6e", l/s}')" >> "$CSV"
  echo "$part $name $label np$np rep$rep: $loop s"
}

GLUE=(-bond_model revised -glue_amount 48 -bond_modulus 39e6 -glue_density 1100)
for rep in $(seq 1 "$REPS"); do
  if [[ -n "$BASE_BIN" ]]; then
    order=("base new"); (( rep % 2 == 0 )) && order=("new base")
    for who in ${order[@]}; do
      b=$BIN; [[ $who == base ]] && b=$BASE_BIN
      one A S1 "$who" "$b" 1 "$rep" "$S1_STEPS" -options_file inputs/bench/s1_settle.opts
      one A S2 "$who" "$b" 1 "$rep" "$S2_STEPS" -options_file inputs/bench/s2_dense.opts
    done
  fi
  for np in 1 2; do
    cases=("unglued glued"); (( rep % 2 == 0 )) && cases=("glued unglued")
    for c in ${cases[@]}; do
      if [[ $c == glued ]]; then one B S2 glued "$BIN" "$np" "$rep" "$S2_STEPS" -options_file inputs/bench/s2_dense.opts "${GLUE[@]}"
      else one B S2 unglued "$BIN" "$np" "$rep" "$S2_STEPS" -options_file inputs/bench/s2_dense.opts; fi
    done
  done
done
rm -rf "$work"
/usr/bin/python3 - "$CSV" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
med = {}
for r in rows:
    med.setdefault((r["part"], r["case"], r["binary"], r["np"]), []).append(float(r["s_per_step"]))
print("| part | scene | build / case | ranks | median ms/step | runs |")
print("|---|---|---|---|---|---|")
for k, v in sorted(med.items()):
    print(f"| {k[0]} | {k[1]} | {k[2]} | {k[3]} | {1e3 * statistics.median(v):.3f} | {len(v)} |")
for part, a, b in (("A", "new", "base"), ("B", "glued", "unglued")):
    for (p, s, lab, np_), v in sorted(med.items()):
        if p == part and lab == a and (p, s, b, np_) in med:
            print(f"{part} {s} np{np_}: {a}/{b} = {statistics.median(v) / statistics.median(med[(p, s, b, np_)]):.3f}")
PY
