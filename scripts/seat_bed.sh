#!/usr/bin/env bash
# The seating protocol (issue 19, docs/load_cases.md "Seating"): before the load cases start, the
# prepared bed is pre-loaded the way a box test or a new track is — N cycles of the service train
# load on the unglued bed (the conventional case: Table 2's friction and k_n, k_s, damping ratio
# 0.01), so that the cases' first cycle is not the bed's collapse under the first 34 kN.
#
#   scripts/seat_bed.sh BED_DIR SEATED_DIR [--cycles N] [--np P] [-- further ballast_dem options]
#     --cycles N   seating cycles (default 10)
#     --np P       MPI ranks      (default 2)
# BED_DIR is a bed from scripts/prepare_bed.sh --sleeper. The seating runs as a load case
# (scripts/run_case.sh conventional BED_DIR SEATED_DIR/seating --cycles N) and ends, like every
# case, at the first step after its last cycle, with the sleeper under f(0) = f(T). SEATED_DIR then
# is a bed for scripts/run_case.sh: bed.h5 (the seating's last checkpoint), bed.opts (BED_DIR's,
# restarting from it) and seat.opts: -train_start at the seated bed's time and -train_ramp 0, so a
# case continues from f(0) without unloading (it still holds f(0) for -train_hold, then bonds and
# starts its cycles). seat.txt summarises the seating (settlement per seating cycle).
# Resumable: run again after a stop and the seating continues from its checkpoint; a finished
# seating is kept. Environment: BUILD, MPIRUN (as scripts/run_case.sh), PYTHON (default /usr/bin/python3).
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
usage="usage: scripts/seat_bed.sh BED_DIR SEATED_DIR [--cycles N] [--np P] [-- options]"
bed=${1:?$usage}
out=${2:?$usage}
shift 2
cycles=10 np=2
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --cycles) cycles=$2; shift 2 ;;
    --np) np=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "seat_bed.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
PYTHON=${PYTHON:-/usr/bin/python3}
[ -f "$bed/bed.opts" ] || { echo "seat_bed.sh: $bed/bed.opts not found: prepare the bed with scripts/prepare_bed.sh $bed --sleeper" >&2; exit 2; }
[[ $cycles =~ ^[1-9][0-9]*$ ]] || { echo "seat_bed.sh: --cycles must be a positive integer, got '$cycles'" >&2; exit 2; }
if [ -f "$out/seat.txt" ]; then
  echo "seat_bed.sh: $out is seated already ($(head -n 1 "$out/seat.txt"))"
  exit 0
fi
mkdir -p "$out"
run=$out/seating
restart=()
if grep -qs "^train load: $cycles cycles done" "$run/run.log"; then
  : # the seating ran to its end; only the seated bed's files are missing
elif [ -f "$run/checkpoint.h5" ]; then
  echo "seat_bed.sh: continuing the seating from $run/checkpoint.h5"
  restart=(-checkpoint_restart "$(cd "$run" && pwd)/checkpoint.h5")
else
  rm -rf "$run"  # stopped before its first checkpoint: start over
fi
if [ ${#restart[@]} -gt 0 ] || [ ! -f "$run/run.log" ]; then
  bash scripts/run_case.sh conventional "$bed" "$run" --np "$np" --cycles "$cycles" -- "${extra[@]}" "${restart[@]}"
fi
grep -q "^train load: $cycles cycles done" "$run/run.log" ||
  { echo "seat_bed.sh: the seating in $run did not finish its $cycles cycles (see $run/run.log)" >&2; exit 1; }
# The seated bed: a copy, so a later case's checkpoints never touch it.
cp "$run/checkpoint.h5" "$out/bed.h5.tmp" && mv "$out/bed.h5.tmp" "$out/bed.h5"
seated=$(cd "$out" && pwd)/bed.h5
sed "s#^-checkpoint_restart .*#-checkpoint_restart $seated#" "$bed/bed.opts" >"$out/bed.opts"
t=$("$PYTHON" -c "import h5py, sys; print(repr(float(h5py.File(sys.argv[1], 'r').attrs['time'])))" "$seated")
{
  echo "# Written by scripts/seat_bed.sh: a case from this seated bed starts its load here, at f(0)."
  echo "-train_start $t"
  echo "-train_ramp 0"
} >"$out/seat.opts"
"$PYTHON" postproc/cycle_analysis.py "$run" --no-plots --label "seating of $(basename "$bed")" >/dev/null
{
  echo "seated bed: $seated, $cycles conventional cycles on $np ranks from $bed/bed.h5, t = $t s"
  "$PYTHON" - "$run/analysis/cycles.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
inc = [1e3 * float(r["settlement_increment"]) for r in rows]
fr = [float(r["share_friction"]) for r in rows]
print(f"seating settlement {1e3 * float(rows[-1]['settlement']):.4f} mm; per cycle [mm]: " + " ".join(f"{v:.4f}" for v in inc))
print(f"friction share per cycle [%]: " + " ".join(f"{v:.1f}" for v in fr))
PY
  grep "^wall time" "$run/case.txt" || true
} | tee "$out/seat.txt"
