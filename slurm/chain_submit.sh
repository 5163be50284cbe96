#!/bin/bash
# A long settlement campaign as a chain of Slurm jobs: submits N jobs of slurm/chain_job.sbatch,
# each depending on the previous one (sbatch --dependency=afterok:<previous> --kill-on-invalid-dep=yes).
# Every job restarts from <run_dir>/checkpoint.h5 if it exists, checkpoints and stops cleanly
# --margin seconds before its time limit (-checkpoint_walltime), and exits 0; the job that reaches
# -time_steps writes <run_dir>/chain.complete, and the jobs after it do nothing. A failed job
# (exit code != 0, or killed at the time limit) cancels the rest of the chain; running this script
# again with the same --run-dir continues from the last checkpoint (and submits nothing when the
# run is complete). Details: docs/slurm.md.
#
#   slurm/chain_submit.sh [options] <options_file|-> [ballast_dem options...]
#     -n, --jobs N       jobs in the chain (default 4)
#     -t, --time T       time limit of each job, sbatch --time format (default 12:00:00)
#     --ntasks P         MPI ranks per job (default 2)
#     --margin S         seconds kept free before each job's time limit (default 300: set-up,
#                        up to 100 steps between walltime checks, the checkpoint and the final output)
#     --run-dir DIR      output and checkpoint folder (default out/chain_<options file name>)
#     --bin PATH         ballast_dem executable (default build/ballast_dem of this repository)
#     --after JOBID      the first job also waits for JOBID (afterok)
#     --afterany         use afterany instead of afterok: the chain goes on after a failed job
#                        (each job restarts from the last good checkpoint)
#     --sbatch "ARGS"    more sbatch arguments, split on blanks (e.g. "--partition=long --account=x")
#     --local            no Slurm: run the jobs here one after the other (also when sbatch is
#                        absent), each with a budget of --time (BALLAST_TIME_LIMIT); stops after
#                        the job that completes the run or after a failed job
# Prints the job ids (also written to <run_dir>/chain.jobs, one a line).
# Example: 10 days of settlement in 12-hour jobs on 64 ranks:
#   slurm/chain_submit.sh -n 20 -t 12:00:00 --ntasks 64 --run-dir out/settle inputs/demo.opts -time_steps 50000000
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -uo pipefail
. "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lib.sh"

jobs=4 time=12:00:00 ntasks=2 margin=300 run_dir="" after="" dep=afterok sbatch_extra="" local=0
while [[ $# -gt 0 ]]; do
  case $1 in
    -n|--jobs) jobs=$2; shift 2 ;;
    -t|--time) time=$2; shift 2 ;;
    --ntasks) ntasks=$2; shift 2 ;;
    --margin) margin=$2; shift 2 ;;
    --run-dir) run_dir=$2; shift 2 ;;
    --bin) BALLAST_DEM=$(readlink -f "$2"); shift 2 ;;
    --after) after=$2; shift 2 ;;
    --afterany) dep=afterany; shift ;;
    --sbatch) sbatch_extra=$2; shift 2 ;;
    --local) local=1; shift ;;
    -h|--help) sed -n '2,/^set -uo/p' "$0" | sed '$d'; exit 0 ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) break ;;
  esac
done
opts=${1:?usage: chain_submit.sh [options] <options_file|-> [ballast_dem options...] (--help)}
shift
[[ $jobs =~ ^[1-9][0-9]*$ ]] || die "--jobs $jobs: a positive integer"
[[ -n $(slurm_time_s "$time") ]] || die "--time $time: not a Slurm time"
if [[ $opts != - ]]; then
  [[ -r $opts ]] || die "options file $opts not readable"
  opts=$(readlink -f "$opts")
fi
[[ -n $run_dir ]] || run_dir=out/chain_$(basename "${opts/#-/cmdline}" .opts)
mkdir -p "$run_dir" || die "cannot create $run_dir"
run_dir=$(readlink -f "$run_dir")
[[ -x $BALLAST_DEM ]] || die "executable $BALLAST_DEM not found (--bin)"
export BALLAST_DEM BALLAST_ROOT BALLAST_MARGIN=$margin
job_script=$BALLAST_ROOT/slurm/chain_job.sbatch

if [[ -f $run_dir/chain.complete ]]; then
  log "the run in $run_dir is complete ($(head -n 1 "$run_dir/chain.complete")): nothing submitted"
  exit 0
fi
if [[ -f $run_dir/checkpoint.h5 ]]; then
  log "$run_dir/checkpoint.h5 exists: the chain continues from it"
fi

if [[ $local -eq 1 ]] || ! have_sbatch; then
  [[ $local -eq 1 ]] || log "sbatch not found: running the chain here without Slurm"
  export BALLAST_TIME_LIMIT=$(slurm_time_s "$time") BALLAST_NP=$ntasks BALLAST_CHAIN_LENGTH=$jobs
  for ((i = 1; i <= jobs; i++)); do
    BALLAST_CHAIN_INDEX=$i bash "$job_script" "$run_dir" "$opts" "$@"
    rc=$?
    if [[ $rc -ne 0 && $dep == afterok ]]; then log "link $i failed (exit code $rc): chain stopped"; exit "$rc"; fi
    if [[ -f $run_dir/chain.complete ]]; then log "run complete after link $i"; exit 0; fi
  done
  log "chain of $jobs links done; the run is not complete yet (run this again to continue)"
  exit 0
fi

# Backup of the walltime stop: SIGTERM to the batch shell (passed on to the ranks: checkpoint and
# stop) half the margin before the limit, in case the run could not check its clock in time.
signal_s=$((margin / 2 > 1 ? margin / 2 : 1))
ids=()
prev=$after
# shellcheck disable=SC2206
extra=($sbatch_extra)
for ((i = 1; i <= jobs; i++)); do
  depend=()
  [[ -n $prev ]] && depend=(--dependency="$dep:$prev" --kill-on-invalid-dep=yes)
  out=$(sbatch --parsable --ntasks="$ntasks" --time="$time" --job-name="ballast-chain-$i" \
    --output="$run_dir/slurm-%j.out" --signal="B:TERM@$signal_s" --export="ALL,BALLAST_CHAIN_INDEX=$i,BALLAST_CHAIN_LENGTH=$jobs" \
    "${depend[@]}" "${extra[@]}" "$job_script" "$run_dir" "$opts" "$@") || die "sbatch failed for link $i"
  id=${out%%;*}
  ids+=("$id")
  log "link $i: job $id${prev:+ ($dep:$prev)}"
  prev=$id
done
printf '%s\n' "${ids[@]}" >"$run_dir/chain.jobs"
echo "chain jobs: ${ids[*]}"
