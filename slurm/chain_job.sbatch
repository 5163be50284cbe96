#!/bin/bash
# One link of a long settlement campaign run as a chain of jobs; submitted by slurm/chain_submit.sh
# (read that script's header and docs/slurm.md first). By hand:
#   sbatch --ntasks=2 --time=12:00:00 slurm/chain_job.sbatch <run_dir> <options_file|-> [ballast_dem options...]
#   bash slurm/chain_job.sbatch <run_dir> <options_file|-> [...]     # without Slurm
# What a link does:
#   1. <run_dir>/chain.complete exists: the run is complete; print so and exit 0 (no run).
#   2. <run_dir>/checkpoint.h5 exists: restart from it (-checkpoint_restart); else a fresh start.
#   3. Run with -output_dir <run_dir> -checkpoint_file <run_dir>/checkpoint.h5 and
#      -checkpoint_walltime = time left (squeue -o %L) - BALLAST_MARGIN (default 300 s), so the run
#      checkpoints and stops cleanly before the time limit. These four options come after the
#      options file and the extra options: they win. ballast_dem's output: <run_dir>/job_<id>.log.
#   4. Exit code != 0: exit with it (the chain's later jobs, afterok, are cancelled).
#      Stopped early ("wall-clock limit reached"/"termination signal ... writing checkpoint" in the
#      log): exit 0, the next link continues from the checkpoint.
#      Ran to -time_steps (summary line "done:" and no early stop): write <run_dir>/chain.complete
#      (last series step, job id, date) and exit 0; later links find it and do nothing.
# Site placeholders: delete one "#" and fill in (or give them to sbatch); the time limit
# should leave room for BALLAST_MARGIN (docs/slurm.md). Module loads: slurm/site.sh.example.
##SBATCH --account=<project>
##SBATCH --partition=<partition>
##SBATCH --time=04:00:00
#SBATCH --job-name=ballast-chain
#SBATCH --output=ballastdem-chain-%j.out
#SBATCH --signal=B:TERM@120
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -uo pipefail
# Find slurm/lib.sh (sbatch runs a copy of this script from slurmd's spool folder).
_d=${BALLAST_ROOT:+$BALLAST_ROOT/slurm}
[[ -n $_d && -f $_d/lib.sh ]] || _d=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if [[ ! -f $_d/lib.sh && -n ${SLURM_JOB_ID:-} ]]; then
  _d=$(dirname "$(scontrol show job "$SLURM_JOB_ID" 2>/dev/null | sed -n 's/^ *Command=\([^ ]*\).*/\1/p' | head -n 1)")
fi
[[ -f $_d/lib.sh ]] || _d=${SLURM_SUBMIT_DIR:-.}/slurm
# shellcheck source=lib.sh
. "$_d/lib.sh" || { echo "ERROR: slurm/lib.sh not found; set BALLAST_ROOT to the repository" >&2; exit 2; }

run_dir=${1:?usage: chain_job.sbatch <run_dir> <options_file|-> [ballast_dem options...]}
opts=${2:?usage: chain_job.sbatch <run_dir> <options_file|-> [ballast_dem options...]}
shift 2
mkdir -p "$run_dir" || die "cannot create $run_dir"
marker=$run_dir/chain.complete
ckpt=$run_dir/checkpoint.h5
link="link ${BALLAST_CHAIN_INDEX:-?} of ${BALLAST_CHAIN_LENGTH:-?}"
id=${SLURM_JOB_ID:-local$$}
log "chain $link, job ${SLURM_JOB_ID:-(no Slurm)} on $(hostname -s), run folder $run_dir"

if [[ -f $marker ]]; then
  log "run complete ($(head -n 1 "$marker")): nothing to do"
  exit 0
fi
file_opt=()
if [[ $opts != - ]]; then
  [[ -r $opts ]] || die "options file $opts not readable"
  file_opt=(-options_file "$opts")
fi
restart=()
if [[ -f $ckpt ]]; then
  restart=(-checkpoint_restart "$ckpt")
  log "restarting from checkpoint $ckpt"
else
  log "no checkpoint in $run_dir: fresh start"
fi
walltime=$(walltime_s)
log "checkpoint and stop after $walltime s of time loop (0 = no limit)"
joblog=$run_dir/job_$id.log
launch --log "$joblog" "$(ballast_np)" "${file_opt[@]}" "$@" -output_dir "$run_dir" -checkpoint_file "$ckpt" \
  "${restart[@]}" -checkpoint_walltime "$walltime"
rc=$?
if [[ $rc -ne 0 ]]; then
  log "ballast_dem failed (exit code $rc): the chain stops here. Once fixed, continue from the last"
  log "checkpoint with slurm/chain_submit.sh --run-dir $run_dir (same options)."
  exit "$rc"
fi
last_step() { [[ -f $run_dir/series.csv ]] && tail -n 1 "$run_dir/series.csv" | cut -d, -f1; }
if stopped_early "$joblog"; then
  log "stopped early at step $(last_step) with a checkpoint; the next link continues"
  if [[ -n ${BALLAST_CHAIN_LENGTH:-} && ${BALLAST_CHAIN_INDEX:-} == "$BALLAST_CHAIN_LENGTH" ]]; then
    log "WARNING: this was the chain's last job and the run is not complete; continue it with"
    log "  slurm/chain_submit.sh --run-dir $run_dir (same options)"
  fi
  exit 0
fi
if finished "$joblog"; then
  echo "step $(last_step), job $id, $(date '+%F %T')" >"$marker"
  log "run complete at step $(last_step): wrote $marker"
  exit 0
fi
log "ballast_dem exited 0 without its summary line: treated as a failure"
exit 1
