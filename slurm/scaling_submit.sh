#!/bin/bash
# Strong and weak scaling: submits one slurm/scaling.sbatch job per rank count and mode, then a
# report job (afterany) that writes <out>/scaling.md with the parallel efficiencies.
#   slurm/scaling_submit.sh [options] [options_file] [-- ballast_dem options...]
#     --mode M            strong, weak or both (default both)
#     --ranks "P1 P2 .."  rank counts (default "1 2 4 8")
#     --strong N,N,N      lattice of the strong runs, the same on every rank count (default 40,20,10)
#     --weak N,N,N        lattice per rank of the weak runs: (nx*P),ny,nz on P ranks (default 20,20,10)
#     --steps N           steps of every run (default 2000)
#     -t, --time T        time limit of each job (default 00:30:00)
#     --out DIR           results folder (default out/scaling)
#     --bin PATH          ballast_dem executable (default build/ballast_dem)
#     --shared            do not ask for whole nodes (the default is sbatch --exclusive, so that
#                         concurrent jobs do not share cores and spoil the timings)
#     --sbatch "ARGS"     more sbatch arguments, split on blanks
#     --local             no Slurm (also when sbatch is absent): run everything here, one run
#                         after the other, with mpirun -np P (set BALLAST_MPIRUN_FLAGS=--oversubscribe
#                         for more ranks than cores)
# The options file, if any, changes the physics of the built-in lattice scene (see scaling.sbatch).
# Prints the job ids; the report job's id is the last.
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -uo pipefail
. "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lib.sh"

mode=both ranks="1 2 4 8" strong=40,20,10 weak=20,20,10 steps=2000 time=00:30:00 out=out/scaling
exclusive=(--exclusive) sbatch_extra="" local=0 opts=-
while [[ $# -gt 0 ]]; do
  case $1 in
    --mode) mode=$2; shift 2 ;;
    --ranks) ranks=$2; shift 2 ;;
    --strong) strong=$2; shift 2 ;;
    --weak) weak=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    -t|--time) time=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --bin) BALLAST_DEM=$(readlink -f "$2"); shift 2 ;;
    --shared) exclusive=(); shift ;;
    --sbatch) sbatch_extra=$2; shift 2 ;;
    --local) local=1; shift ;;
    -h|--help) sed -n '2,/^set -uo/p' "$0" | sed '$d'; exit 0 ;;
    --) shift; break ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) opts=$(readlink -f "$1"); shift ;;
  esac
done
case $mode in
  both) modes=(strong weak) ;;
  strong|weak) modes=("$mode") ;;
  *) die "--mode $mode: strong, weak or both" ;;
esac
[[ $opts == - || -r $opts ]] || die "options file $opts not readable"
[[ -x $BALLAST_DEM ]] || die "executable $BALLAST_DEM not found (--bin)"
mkdir -p "$out" || die "cannot create $out"
out=$(readlink -f "$out")
export BALLAST_DEM BALLAST_ROOT
script=$BALLAST_ROOT/slurm/scaling.sbatch
lattice_of() { if [[ $1 == strong ]]; then echo "$strong"; else echo "$weak"; fi; }

if [[ $local -eq 1 ]] || ! have_sbatch; then
  [[ $local -eq 1 ]] || log "sbatch not found: running the study here without Slurm"
  failed=0
  for m in "${modes[@]}"; do
    for p in $ranks; do
      BALLAST_NP=$p bash "$script" "$m" "$out" "$(lattice_of "$m")" "$steps" "$opts" "$@" || failed=$((failed + 1))
    done
  done
  bash "$script" --report "$out"
  [[ $failed -eq 0 ]]
  exit
fi

# shellcheck disable=SC2206
extra=($sbatch_extra)
ids=()
for m in "${modes[@]}"; do
  for p in $ranks; do
    id=$(sbatch --parsable --ntasks="$p" --time="$time" "${exclusive[@]}" --job-name="ballast-$m-$p" \
      --output="$out/slurm-%j.out" "${extra[@]}" "$script" "$m" "$out" "$(lattice_of "$m")" "$steps" "$opts" "$@") \
      || die "sbatch failed ($m, $p ranks)"
    id=${id%%;*}
    ids+=("$id")
    log "$m on $p ranks: job $id"
  done
done
dep=$(IFS=:; echo "${ids[*]}")
id=$(sbatch --parsable --ntasks=1 --time=00:05:00 --job-name=ballast-scaling-report --output="$out/slurm-%j.out" \
  --dependency="afterany:$dep" "${extra[@]}" "$script" --report "$out") || die "sbatch failed (report)"
id=${id%%;*}
ids+=("$id")
log "report: job $id -> $out/scaling.md"
echo "scaling jobs: ${ids[*]}"
