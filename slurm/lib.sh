# Shared functions of the slurm/ scripts (sourced, not run). Documentation: docs/slurm.md.
#
# Every script works with and without Slurm:
#   - inside a Slurm job (SLURM_JOB_ID set) ballast_dem is started by `mpirun -np N` inside the
#     allocation (Open MPI reads the allocation from the environment), or by
#     `srun --mpi=pmix -n N` with BALLAST_LAUNCHER=srun;
#   - outside Slurm (SLURM_JOB_ID unset, e.g. `bash slurm/run_case.sbatch ...`) by plain
#     `mpirun -np N`.
# The submit scripts (chain_submit.sh, scaling_submit.sh) run their jobs one after the other in the
# foreground when `sbatch` is absent or with --local.
#
# Environment (all optional):
#   BALLAST_ROOT          repository root (default: the folder above this file)
#   BALLAST_SITE          site set-up sourced first, e.g. module loads (default: slurm/site.sh if it
#                         exists; see slurm/site.sh.example)
#   BALLAST_DEM           executable (default: $BALLAST_ROOT/build/ballast_dem)
#   BALLAST_NP            ranks (default: SLURM_NTASKS inside a job, else nproc)
#   BALLAST_LAUNCHER      mpirun (default) or srun (inside a job only)
#   BALLAST_SRUN_MPI      srun's --mpi plugin (default pmix)
#   BALLAST_MPIRUN        mpirun command (default: $MPIEXEC, else mpirun)
#   BALLAST_MPIRUN_FLAGS  extra mpirun flags, split on blanks (e.g. "--oversubscribe")
#   BALLAST_MARGIN        seconds kept free before the job's time limit (default 300)
#   BALLAST_TIME_LIMIT    time budget in seconds, counted from the job start; overrides the limit
#                         read from squeue (and gives a budget outside Slurm)
#   BALLAST_WALLTIME      value of -checkpoint_walltime, overrides everything above (0 = off)

BALLAST_ROOT=${BALLAST_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}
# The site's set-up (module loads, a Spack environment, launcher choice): slurm/site.sh.example.
BALLAST_SITE=${BALLAST_SITE:-$BALLAST_ROOT/slurm/site.sh}
if [[ -f $BALLAST_SITE ]]; then
  # shellcheck disable=SC1090
  . "$BALLAST_SITE" || { echo "ERROR: BALLAST_SITE $BALLAST_SITE failed" >&2; exit 2; }
fi
BALLAST_DEM=${BALLAST_DEM:-$BALLAST_ROOT/build/ballast_dem}
export BALLAST_ROOT BALLAST_DEM
# Open MPI refuses to run as root unless told (containers, CI).
if [[ $(id -u) -eq 0 ]]; then
  export OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1}
  export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}
fi

log() { echo "[$(date +%H:%M:%S)] $*"; }
die() { echo "ERROR: $*" >&2; exit 2; }

in_slurm_job() { [[ -n ${SLURM_JOB_ID:-} ]]; }
have_sbatch() { command -v sbatch >/dev/null 2>&1; }

# Ranks of this run.
ballast_np() {
  if [[ -n ${BALLAST_NP:-} ]]; then echo "$BALLAST_NP"
  elif in_slurm_job && [[ -n ${SLURM_NTASKS:-} ]]; then echo "$SLURM_NTASKS"
  else nproc
  fi
}

# slurm_time_s <time>: seconds of a Slurm time ("minutes", "minutes:seconds",
# "hours:minutes:seconds", "days-hours", "days-hours:minutes", "days-hours:minutes:seconds": the
# forms of `sbatch --time` and of `squeue -o %L`); nothing for UNLIMITED, NOT_SET, INVALID.
slurm_time_s() {
  local t=${1// /} days=0
  [[ $t =~ ^[0-9]+(-[0-9]+)?(:[0-9]+){0,2}$ ]] || return 0
  local -a f
  if [[ $t == *-* ]]; then
    days=${t%%-*}
    IFS=: read -r -a f <<<"${t#*-}"
    while [[ ${#f[@]} -lt 3 ]]; do f+=(0); done  # d-h, d-h:m
  else
    IFS=: read -r -a f <<<"$t"
    case ${#f[@]} in
      1) f=(0 "${f[0]}" 0) ;;           # minutes
      2) f=(0 "${f[0]}" "${f[1]}") ;;   # minutes:seconds
    esac
  fi
  echo $((10#$days * 86400 + 10#${f[0]} * 3600 + 10#${f[1]} * 60 + 10#${f[2]}))
}

# Seconds left before the job is killed, or nothing if unknown or unlimited.
BALLAST_T0=${BALLAST_T0:-$(date +%s)}  # when this script started (BALLAST_TIME_LIMIT counts from it)
time_left_s() {
  if [[ -n ${BALLAST_TIME_LIMIT:-} ]]; then
    echo $((BALLAST_TIME_LIMIT - ($(date +%s) - BALLAST_T0)))
    return
  fi
  in_slurm_job || return 0
  local left
  left=$(squeue -h -j "$SLURM_JOB_ID" -o %L 2>/dev/null | head -n 1)
  slurm_time_s "$left"
}

# -checkpoint_walltime for a run started now: the time left minus the margin, at least 1 s; 0 (off)
# when there is no known limit.
walltime_s() {
  if [[ -n ${BALLAST_WALLTIME:-} ]]; then echo "$BALLAST_WALLTIME"; return; fi
  local margin=${BALLAST_MARGIN:-300} left
  left=$(time_left_s)
  if [[ -z $left ]]; then echo 0; return; fi
  local w=$((left - margin))
  if [[ $w -lt 1 ]]; then
    echo "WARNING: only ${left} s left and a margin of ${margin} s: -checkpoint_walltime 1" >&2
    w=1
  fi
  echo "$w"
}

# launch [--log FILE] <np> <ballast_dem options...>: run ballast_dem on np ranks, wait, return its
# exit code. With --log the output goes to FILE (and is copied to stdout at the end).
# SIGTERM/SIGINT to this shell (e.g. `sbatch --signal=B:TERM@600`, `scancel --batch --signal=TERM`)
# is passed on to the ranks, which then checkpoint and stop together: under mpirun the ranks are
# signalled directly, because Open MPI's mpirun kills them about 1 s after forwarding a SIGTERM,
# usually before the checkpoint is written; under srun through `scancel --signal=TERM <job>` (the
# job's steps), because srun itself kills its tasks on SIGTERM.
launch() {
  local logf=""
  if [[ $1 == --log ]]; then logf=$2; shift 2; fi
  local np=$1
  shift
  local -a cmd
  if in_slurm_job && [[ ${BALLAST_LAUNCHER:-mpirun} == srun ]]; then
    cmd=(srun --mpi="${BALLAST_SRUN_MPI:-pmix}" -n "$np" "$BALLAST_DEM" "$@")
  else
    # shellcheck disable=SC2206
    cmd=(${BALLAST_MPIRUN:-${MPIEXEC:-mpirun}} -np "$np" ${BALLAST_MPIRUN_FLAGS:-} "$BALLAST_DEM" "$@")
  fi
  [[ -x $BALLAST_DEM ]] || die "executable $BALLAST_DEM not found (set BALLAST_DEM)"
  log "launch: ${cmd[*]}"
  if [[ -n $logf ]]; then
    log "output: $logf"
    "${cmd[@]}" >"$logf" 2>&1 &
  else
    "${cmd[@]}" &
  fi
  _launch_pid=$!
  _launch_sig=0
  trap '_launch_sig=1; _launch_forward TERM' TERM
  trap '_launch_sig=1; _launch_forward INT' INT
  local rc last=0
  while :; do
    _launch_sig=0
    wait "$_launch_pid"
    rc=$?
    # A trapped signal interrupts `wait`; wait again for the real exit code.
    if [[ $_launch_sig -eq 1 ]]; then last=$rc; continue; fi
    [[ $rc -eq 127 && $last -ne 0 ]] && rc=$last  # already reaped while handling the signal
    break
  done
  trap - TERM INT
  if [[ -n $logf ]]; then cat "$logf"; fi
  log "exit code $rc"
  return "$rc"
}
_launch_forward() {
  local sig=$1
  if in_slurm_job && [[ ${BALLAST_LAUNCHER:-mpirun} == srun ]]; then
    # srun kills its tasks on SIGTERM; signal the job's steps (its tasks) through the controller.
    log "SIG$sig received: scancel --signal=TERM $SLURM_JOB_ID (the ranks checkpoint and stop)"
    scancel --signal=TERM "$SLURM_JOB_ID" 2>/dev/null || kill -TERM "$_launch_pid" 2>/dev/null || true
    return
  fi
  local pids
  pids=$(pgrep -P "$_launch_pid" 2>/dev/null | paste -sd " " -)
  log "SIG$sig received: SIGTERM to ranks ${pids:-(none yet: mpirun $_launch_pid)} (checkpoint and stop)"
  # shellcheck disable=SC2086
  kill -TERM ${pids:-$_launch_pid} 2>/dev/null || true
}

# stopped_early <log>: the run stopped before its last step (walltime or signal) and wrote a
# checkpoint; finished <log>: it printed its summary.
stopped_early() { grep -Eq '^(wall-clock limit reached|termination signal) at step [0-9]+: writing checkpoint' "$1"; }
finished() { grep -q '^done: ' "$1"; }
