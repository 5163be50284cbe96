#!/bin/bash
# Campaigns as a job array.
# Without arguments: the paper's box test, i.e. the default campaign of scripts/campaign.sh (bed
# seeds 1-3, seated; conventional, glue 33 and glue 48; 100 cycles on seed 1, 10 on the others) in
# ./campaign (BALLAST_CAMPAIGN_DIR to choose), one unit per array task (0-8), then the report:
#   jid=$(sbatch --parsable --ntasks=2 --time=12:00:00 slurm/campaign.sbatch)
#   sbatch --dependency=afterany:$jid --ntasks=1 slurm/campaign.sbatch --campaign campaign --report
# Submitting it again continues every unfinished unit.
# With options files: array index i runs the i-th file (0-based) of the list; any list of any
# length, give --array=0-(n-1) for n files.
#   sbatch --array=0-2 --ntasks=2 slurm/campaign.sbatch [--out DIR] a.opts b.opts c.opts [-- extra options]
# Without Slurm (or in a job that is not an array) the cases run one after the other:
#   bash slurm/campaign.sbatch [--out DIR] a.opts b.opts c.opts [-- extra options]
# (BALLAST_CASE=i runs case i only).
#   --out DIR   each case writes to DIR/<name of its options file without .opts> (-output_dir; the
#               checkpoint goes there too). Without --out the options files' own -output_dir count.
#   -- ...      ballast_dem options for every case, after the file (they win over it).
# Each case stops cleanly BALLAST_MARGIN s (default 300) before the time limit with a checkpoint
# (-checkpoint_walltime), like run_case.sbatch. Environment as in slurm/lib.sh.
#
# A box-test campaign of scripts/campaign.sh (beds, seating, cases x seeds, reports) as an array:
#   scripts/campaign.sh DIR --config my.conf --plan      # the units; the last line is the report's
#   jid=$(sbatch --parsable --array=0-$((N - 1)) --ntasks=2 --time=12:00:00 slurm/campaign.sbatch --campaign DIR)
#   sbatch --dependency=afterany:$jid --ntasks=1 slurm/campaign.sbatch --campaign DIR --report
# Task i runs unit i (scripts/campaign.sh DIR --only i) with its seed's bed and seating first (tasks
# of one seed take turns on them) and stops before the time limit with a checkpoint; submitting the
# same array again continues every unfinished unit and skips the finished ones. Without Slurm,
# `bash slurm/campaign.sbatch --campaign DIR` runs the whole campaign in this shell.
# Site placeholders: delete one "#" and fill in (or give them to sbatch); the time limit
# should leave room for BALLAST_MARGIN (docs/slurm.md). Module loads: slurm/site.sh.example.
##SBATCH --account=<project>
##SBATCH --partition=<partition>
##SBATCH --time=04:00:00
#SBATCH --job-name=ballast-campaign
#SBATCH --output=ballastdem-campaign-%A_%a.out
#SBATCH --array=0-8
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

# No arguments: the default box-test campaign (its folder is created with the default configuration).
if [[ $# -eq 0 ]]; then
  set -- --campaign "${BALLAST_CAMPAIGN_DIR:-${SLURM_SUBMIT_DIR:-.}/campaign}"
  log "no arguments: the default box-test campaign in $2 (scripts/campaign.sh $2 --plan lists its units)"
fi
if [[ ${1:-} == --campaign ]]; then
  cdir=${2:?--campaign needs the campaign folder}
  shift 2
  if [[ ${1:-} == --report ]]; then
    n=$(bash "$BALLAST_ROOT/scripts/campaign.sh" "$cdir" --plan | tail -n 1 | cut -d' ' -f1)
    exec bash "$BALLAST_ROOT/scripts/campaign.sh" "$cdir" --only "$n"
  fi
  i=${BALLAST_CASE:-${SLURM_ARRAY_TASK_ID:-}}
  w=$(walltime_s)
  if [[ -n $i ]]; then
    log "campaign $cdir: unit $i (job ${SLURM_JOB_ID:-(no Slurm)}), wall time ${w:-0} s"
    exec bash "$BALLAST_ROOT/scripts/campaign.sh" "$cdir" --only "$i" --walltime "${w:-0}"
  fi
  exec bash "$BALLAST_ROOT/scripts/campaign.sh" "$cdir" --walltime "${w:-0}"
fi
out=""
cases=()
extra=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --out) out=${2:?--out needs a folder}; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) cases+=("$1"); shift ;;
  esac
done
[[ ${#cases[@]} -gt 0 ]] || die "no options files given (--out and -- need a list of options files; without any argument the default box-test campaign runs)"

# run_one <index>: one case; returns ballast_dem's exit code.
run_one() {
  local i=$1 f=${cases[$1]} name dir_opt=()
  [[ -r $f ]] || { echo "ERROR: case $i: options file $f not readable" >&2; return 2; }
  name=$(basename "$f" .opts)
  if [[ -n $out ]]; then
    mkdir -p "$out/$name"
    dir_opt=(-output_dir "$out/$name")
  fi
  log "case $i of ${#cases[@]}: $f${out:+ -> $out/$name} (job ${SLURM_JOB_ID:-(no Slurm)})"
  launch "$(ballast_np)" -options_file "$f" "${dir_opt[@]}" -checkpoint_walltime "$(walltime_s)" "${extra[@]}"
}

if [[ -n ${BALLAST_CASE:-${SLURM_ARRAY_TASK_ID:-}} ]]; then
  i=${BALLAST_CASE:-$SLURM_ARRAY_TASK_ID}
  [[ $i =~ ^[0-9]+$ && $i -lt ${#cases[@]} ]] || die "array index $i: only ${#cases[@]} cases (${cases[*]})"
  run_one "$i"
  exit
fi
failed=0
for i in "${!cases[@]}"; do
  run_one "$i" || failed=$((failed + 1))
done
log "$((${#cases[@]} - failed)) of ${#cases[@]} cases succeeded"
[[ $failed -eq 0 ]]
