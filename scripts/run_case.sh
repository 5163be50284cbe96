#!/usr/bin/env bash
# One load case of the box test from a prepared bed (docs/reproduction.md):
#   scripts/run_case.sh CASE BED_DIR OUT_DIR [options] [-- further ballast_dem options]
# CASE is conventional, glue33 or glue48 (inputs/box/CASE.opts) or a path to an options file;
# BED_DIR holds bed.h5 and bed.opts from scripts/prepare_bed.sh --sleeper, or a seated bed from
# scripts/seat_bed.sh (its seat.opts, read after the case's options, starts the case from the
# seated state: the load's origin there and no ramp, the seating having left the sleeper at f(0)).
#     --np N        MPI ranks                          (default 2)
#     --cycles N    train cycles                       (default 100, inputs/box/load_case.opts)
#     --scale S     train load x S (axle load and f_const), for a sleeper of S times the paper's
#                   bottom area: the same pressure      (default 1)
# Writes OUT_DIR/series.csv|h5, snapshots, checkpoint.h5, run.log (the engine's log; a restart
# appends to it), wall_times.txt (one line per run of the case) and case.txt (what ran, the wall time
# of the last run and the sum over all runs). Restart a case that stopped: run the same command with
# -- -checkpoint_restart OUT_DIR/checkpoint.h5 (it keeps its train origin and cycle count).
# Environment: BUILD (default build), MPIRUN (default mpirun).
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
case_name=${1:?usage: scripts/run_case.sh CASE BED_DIR OUT_DIR [options]}
bed=${2:?usage: scripts/run_case.sh CASE BED_DIR OUT_DIR [options]}
out=${3:?usage: scripts/run_case.sh CASE BED_DIR OUT_DIR [options]}
shift 3
np=2 cycles= scale=1
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --np) np=$2; shift 2 ;;
    --cycles) cycles=$2; shift 2 ;;
    --scale) scale=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "run_case.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
case_file=$case_name
[ -f "$case_file" ] || case_file=inputs/box/$case_name.opts
[ -f "$case_file" ] || { echo "run_case.sh: no case '$case_name' (neither a file nor inputs/box/$case_name.opts)" >&2; exit 2; }
[ -f "$bed/bed.opts" ] || { echo "run_case.sh: $bed/bed.opts not found: prepare the bed with scripts/prepare_bed.sh $bed --sleeper" >&2; exit 2; }
BUILD=${BUILD:-build}
MPIRUN=${MPIRUN:-mpirun}
export OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1} OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}
export OMPI_MCA_rmaps_base_oversubscribe=${OMPI_MCA_rmaps_base_oversubscribe:-1}
# The bed's state is BED_DIR/bed.h5 whatever bed.opts says (its -checkpoint_restart names the folder
# the bed was prepared in): a bed folder can be moved or shared. A resume's -checkpoint_restart
# (after --) comes later and wins.
opts=(-options_file "$bed/bed.opts" -checkpoint_restart "$(cd "$bed" && pwd)/bed.h5"
      -options_file inputs/box/load_case.opts -options_file "$case_file")
[ -f "$bed/seat.opts" ] && opts+=(-options_file "$bed/seat.opts")
[ -n "$cycles" ] && opts+=(-train_cycles "$cycles")
if [ "$scale" != 1 ]; then
  opts+=(-train_axle_load "$(python3 -c "print(17000 * 9.81 * $scale)")" -train_fconst "$(python3 -c "print(4000 * $scale)")")
fi
# A new case needs a fresh folder: a restart keeps the series rows up to its step, and rows of
# another case there would be kept with them.
if [[ " ${extra[*]} " != *" -checkpoint_restart "* ]] && [ -e "$out/series.csv" ]; then
  echo "run_case.sh: $out already holds a case (series.csv); remove it or choose another folder" >&2
  exit 2
fi
mkdir -p "$out"
t0=$SECONDS
"$MPIRUN" -np "$np" "$BUILD/ballast_dem" "${opts[@]}" -output_dir "$out" -checkpoint_file "$out/checkpoint.h5" "${extra[@]}" |
  tee -a "$out/run.log"
{
  echo "case $case_name ($case_file) from $bed/bed.h5 on $np ranks${cycles:+, $cycles cycles}, load scale $scale"
  echo "options: ${opts[*]} ${extra[*]}"
  grep "^train cycles start\|^train load:" "$out/run.log" || true
  grep "^done:" -A1 "$out/run.log" || true
  # A resumed case (-- -checkpoint_restart ...) adds its own time: run.log and wall_times.txt are
  # appended, so the case's wall time is the sum over its runs.
  echo $((SECONDS - t0)) >>"$out/wall_times.txt"
  echo "wall time $((SECONDS - t0)) s; the case's $(grep -c . "$out/wall_times.txt") run(s) took $(awk '{ s += $1 } END { print s }' "$out/wall_times.txt") s"
} | tee "$out/case.txt"
