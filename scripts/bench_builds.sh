#!/usr/bin/env bash
# Is a new build as fast as a base build? Paired runs, alternating order, of the benchmark scenes
# and the demo's glued box; time per step from the time loop alone ("done: N steps in X s", set-up
# excluded), peak RSS from /usr/bin/time -v, every run's -log_view kept.
#
#   scripts/bench_builds.sh BASE_BUILD NEW_BUILD [REPS]        (default 3)
# Environment: OUT=docs/bench/<date>-builds  NPS="1 2"
#              BED=<prepared bed folder> BOX=<a checkpoint of the glued case from it>: adds the demo's
#              glued box, BOX_STEPS steps from BOX (e.g. compare_builds.sh's demo checkpoint, past
#              the cycles' start: the bed is bonded and loaded)
#              S1_STEPS=2000 S2_STEPS=1000 GLUED_STEPS=500 BOX_STEPS=20000
# Writes OUT/runs.csv (scene,binary,np,rep,steps,loop_s,ms_per_step,maxrss_kb) and OUT/summary.md
# (medians and the median of the paired new/base ratios).
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
base=$(readlink -f "${1:?usage: bench_builds.sh BASE_BUILD NEW_BUILD [REPS]}")/ballast_dem
new=$(readlink -f "${2:?usage: bench_builds.sh BASE_BUILD NEW_BUILD [REPS]}")/ballast_dem
REPS=${3:-3}
OUT=${OUT:-docs/bench/$(date -u +%Y%m%d)-builds}
NPS=${NPS:-"1 2"}
mkdir -p "$OUT/logs"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
work=$(mktemp -d -p "${TMPDIR:-/tmp}")
GLUE=(-bond_model revised -glue_amount 48 -bond_modulus 39e6 -glue_density 1100)
CSV=$OUT/runs.csv
echo "scene,binary,np,rep,steps,loop_s,ms_per_step,maxrss_kb" > "$CSV"
{
  echo "# base: $base"
  echo "# new:  $new ($(git rev-parse --short HEAD)$(git diff --quiet || echo ', uncommitted changes'))"
  echo "# cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores"
} > "$OUT/versions.txt"

# one SCENE LABEL BIN NP REP STEPS [options...]
one() {
  local scene=$1 label=$2 bin=$3 np=$4 rep=$5 steps=$6
  shift 6
  local tag=${scene}_${label}_np${np}_r${rep}
  /usr/bin/time -v -o "$OUT/logs/time.$tag" mpirun -np "$np" --oversubscribe "$bin" "$@" -output_dir "$work/$tag" \
    -output_final_dump "$work/$tag/dump.txt" -checkpoint_at_end false -log_view ":$OUT/logs/logview.$tag.txt" \
    > "$OUT/logs/log.$tag" 2>&1
  local loop n rss
  read -r n loop < <(sed -n 's/^done: \([0-9]*\) steps in \([0-9.]*\) s.*/\1 \2/p' "$OUT/logs/log.$tag")
  rss=$(awk -F': ' '/Maximum resident set size/{print $2}' "$OUT/logs/time.$tag")
  echo "$scene,$label,$np,$rep,$n,$loop,$(awk -v l="$loop" -v s="$n" 'BEGIN{printf "%.4f", 1e3*l/s}'),$rss" >> "$CSV"
  echo "$scene $label np$np rep$rep: $n steps in $loop s"
}

scene() {  # scene NAME STEPS [options...] - both binaries, every rank count, alternating order
  local name=$1 steps=$2
  shift 2
  for np in $NPS; do
    local order="base new"
    (( rep % 2 == 0 )) && order="new base"
    for who in $order; do
      local bin=$base
      [ "$who" = new ] && bin=$new
      one "$name" "$who" "$bin" "$np" "$rep" "$steps" "$@"
    done
  done
}

for rep in $(seq 1 "$REPS"); do
  scene S1 "${S1_STEPS:-2000}" -options_file inputs/bench/s1_settle.opts -time_steps "${S1_STEPS:-2000}"
  scene S2 "${S2_STEPS:-1000}" -options_file inputs/bench/s2_dense.opts -time_steps "${S2_STEPS:-1000}"
  scene S2_glued "${GLUED_STEPS:-500}" -options_file inputs/bench/s2_dense.opts "${GLUE[@]}" -time_steps "${GLUED_STEPS:-500}"
  if [ -n "${BED:-}" ] && [ -n "${BOX:-}" ]; then
    box_step=$(/usr/bin/python3 mpi_tests/regression/checkpoint_tool.py step "$BOX")
    scene box_glued "${BOX_STEPS:-20000}" -options_file "$BED/bed.opts" -options_file inputs/box/load_case.opts \
      -options_file inputs/box/glue48.opts -train_cycles 2 -train_axle_load 41692.5 -train_fconst 1000 -train_ramp 0.02 \
      -train_hold 0.03 -checkpoint_restart "$BOX" -time_steps "$((box_step + ${BOX_STEPS:-20000}))" \
      -output_series_every 5000 -output_snapshots false
  fi
done

python3 - "$CSV" > "$OUT/summary.md" <<'EOF'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
keys = sorted({(r["scene"], r["np"]) for r in rows})
print("| scene | ranks | base ms/step | new ms/step | new/base (median of pairs) | pairs | base peak RSS MB | new peak RSS MB |")
print("|---|---|---|---|---|---|---|---|")
for scene, np_ in keys:
    sel = [r for r in rows if r["scene"] == scene and r["np"] == np_]
    by = {w: {r["rep"]: r for r in sel if r["binary"] == w} for w in ("base", "new")}
    reps = sorted(set(by["base"]) & set(by["new"]))
    ratios = [float(by["new"][k]["ms_per_step"]) / float(by["base"][k]["ms_per_step"]) for k in reps]
    med = lambda w, f: statistics.median(float(by[w][k][f]) for k in reps)
    print("| %s | %s | %.3f | %.3f | **%.3f** (%s) | %d | %.1f | %.1f |" % (
        scene, np_, med("base", "ms_per_step"), med("new", "ms_per_step"), statistics.median(ratios),
        ", ".join("%.3f" % x for x in ratios), len(reps), med("base", "maxrss_kb") / 1024, med("new", "maxrss_kb") / 1024))
EOF
cat "$OUT/summary.md"
