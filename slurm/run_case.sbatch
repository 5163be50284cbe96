#!/bin/bash
# One ballastdem case as a batch job. Submit from the repository root:
#   sbatch --ntasks=8 --time=02:00:00 slurm/run_case.sbatch inputs/demo.opts [extra options]
# or run it without Slurm (plain `mpirun -np $BALLAST_NP`, default nproc ranks):
#   bash slurm/run_case.sbatch inputs/demo.opts [extra options]
# The options file may be `-` (no file: everything on the command line). Extra options come after
# the file and win over it (also over the -checkpoint_walltime set here).
#
# The run writes a checkpoint and stops cleanly BALLAST_MARGIN seconds (default 300) before the
# time limit (-checkpoint_walltime = time left from `squeue -o %L` minus the margin), so a
# follow-up job can continue it:
#   sbatch --dependency=afterok:<jobid> slurm/run_case.sbatch inputs/demo.opts -checkpoint_restart out/demo/checkpoint.h5
# (slurm/chain_submit.sh automates such chains). SIGTERM to the batch shell (the --signal below,
# `scancel --signal=TERM --batch`) is passed on to the ranks: checkpoint and clean stop.
# Environment: BALLAST_DEM (executable, default build/ballast_dem), BALLAST_NP, BALLAST_MARGIN,
# BALLAST_TIME_LIMIT, BALLAST_WALLTIME, BALLAST_LAUNCHER=mpirun|srun (slurm/lib.sh, docs/slurm.md).
# Site placeholders: delete one "#" and fill in (or give them to sbatch); the time limit
# should leave room for BALLAST_MARGIN (docs/slurm.md). Module loads: slurm/site.sh.example.
##SBATCH --account=<project>
##SBATCH --partition=<partition>
##SBATCH --time=04:00:00
#SBATCH --job-name=ballastdem
#SBATCH --output=ballastdem-%j.out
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

opts=${1:?usage: run_case.sbatch <options_file|-> [ballast_dem options...]}
shift
file_opt=()
if [[ $opts != - ]]; then
  [[ -r $opts ]] || die "options file $opts not readable"
  file_opt=(-options_file "$opts")
fi
log "job ${SLURM_JOB_ID:-(no Slurm)} on $(hostname -s): $(ballast_np) ranks, options ${opts}"
launch "$(ballast_np)" "${file_opt[@]}" -checkpoint_walltime "$(walltime_s)" -log_view "$@"
