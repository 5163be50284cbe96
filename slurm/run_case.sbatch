#!/bin/bash
# One ballastdem case as a batch job. Submit from the repository root:
#   sbatch --ntasks=8 --time=02:00:00 slurm/run_case.sbatch inputs/demo.opts [extra options]
# The run writes a checkpoint and stops cleanly a few minutes before the time limit
# (-checkpoint_walltime), so a follow-up job can continue it:
#   sbatch --dependency=afterok:<jobid> slurm/run_case.sbatch inputs/demo.opts -checkpoint_restart out/demo/checkpoint.h5
#SBATCH --job-name=ballastdem
#SBATCH --output=ballastdem-%j.out
#SBATCH --signal=TERM@120
set -euo pipefail
opts=${1:?options file}
shift
# Leave 5 minutes of the allocation for the final checkpoint and output.
limit_s=0
if [ -n "${SLURM_JOB_ID:-}" ]; then
  end=$(squeue -h -j "$SLURM_JOB_ID" -o %e 2>/dev/null || true)
  if [ -n "$end" ] && [ "$end" != "N/A" ]; then
    limit_s=$(( $(date -d "$end" +%s) - $(date +%s) - 300 ))
  fi
fi
launcher=(mpirun)
command -v srun > /dev/null && [ -n "${SLURM_JOB_ID:-}" ] && launcher=(srun)
# srun delivers SIGTERM to every rank (the ranks then checkpoint and stop together); mpirun would
# kill the ranks about a second after forwarding it, so under mpirun rely on -checkpoint_walltime.
exec "${launcher[@]}" build/ballast_dem -options_file "$opts" -checkpoint_walltime "$limit_s" -log_view "$@"
