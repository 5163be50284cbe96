#!/usr/bin/env bash
# One campaign command (issue 19, docs/reproduction.md "Campaigns"): beds -> seating -> cases x
# seeds -> analyses -> comparison, scoring and settlement-law reports, resumable.
#
#   scripts/campaign.sh DIR [--config FILE] [--plan] [--only K] [--walltime S] [--no-report]
#
# The first run copies the configuration (FILE, else the defaults below) to DIR/campaign.conf; every
# later run of the same command reads DIR/campaign.conf and continues: finished beds, seatings and
# runs are kept, a run that stopped (crash, kill, wall-clock limit) continues from its checkpoint,
# one that stopped before its first checkpoint starts over. The campaign's progress (cycles done of
# all runs) is printed after every step.
#   --plan        print the numbered units (one per case x seed, then the report) and exit
#   --only K      run unit K only, with its seed's bed and seating first (a Slurm array task:
#                 slurm/campaign.sbatch --campaign DIR); concurrent tasks of one seed take turns on its
#                 bed and seating (flock)
#   --walltime S  stop cleanly after S seconds: the running engine checkpoints and stops
#                 (-checkpoint_walltime), nothing else starts; run the command again to continue
#   --no-report   skip the analyses
#   --export OUT  copy what must survive the campaign's machine to OUT (configuration, log without
#                 progress lines, bed and seating summaries, every run's case.txt and cycle tables,
#                 the report with its figures; no snapshots, checkpoints or series files) and exit:
#                 for docs/bench/
# Layout: DIR/beds/seed<S> (scripts/prepare_bed.sh), DIR/seated/seed<S> (scripts/seat_bed.sh),
# DIR/runs/<case>/seed<S> (scripts/run_case.sh, then postproc/cycle_analysis.py into analysis/),
# DIR/report/ (compare_cases.py on the first seed, score_reproduction.py over the seeds,
# settlement_laws.py per case over its seeds), DIR/campaign.log (what ran, wall times).
# Configuration (bash, KEY=VALUE):
#   seeds="1 2 3"                       bed seeds
#   cases="conventional glue33 glue48"  case names: inputs/box/<name>.opts, or case_file_<name>=FILE
#                                       with extra ballast_dem options case_options_<name>="..."
#                                       (e.g. glue-density variants)
#   cycles=100                          train cycles of the first seed's runs
#   seed_cycles=10                      train cycles of the other seeds' runs
#                                       per case: case_cycles_<name>=N (every seed it runs on) and
#                                       case_seeds_<name>="1" (default: every seed), e.g. a
#                                       1,000-cycle conventional run on the first seed only:
#                                       cases="... conventional_long" case_file_conventional_long=conventional
#                                       case_cycles_conventional_long=1000 case_seeds_conventional_long=1
#   seat_cycles=10                      seating cycles (0: the cases start from the prepared bed)
#   np=2                                MPI ranks per engine run
#   bed_options="--sleeper"             scripts/prepare_bed.sh options (--seed and --np are added)
#   bed_command=""                      instead of prepare_bed.sh: a command run as
#                                       `bash -c "$bed_command" _ BED_DIR SEED NP` that leaves
#                                       BED_DIR/bed.opts, bed.h5 and bed.txt (e.g. a small test scene)
#   case_options="-time_safety 0.4"     ballast_dem options of the seating and every case (f = 0.4
#                                       is also the box cases' own default since 2026-12-24:
#                                       docs/load_cases.md, "Time step")
#   law_targets="1e3,1e4,1e5,1e6"       cycle counts the settlement laws extrapolate to
# Environment: BUILD, MPIRUN (as scripts/run_case.sh), PYTHON (default /usr/bin/python3),
#   OMPI_MCA_hwloc_base_binding_policy (default none here: see below).
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -uo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
usage="usage: scripts/campaign.sh DIR [--config FILE] [--plan] [--only K] [--walltime S] [--no-report] [--export OUT]"
dir=${1:?$usage}
shift
config="" plan=0 only="" walltime=0 report=1 export=""
while [ $# -gt 0 ]; do
  case "$1" in
    --config) config=${2:?--config needs a file}; shift 2 ;;
    --plan) plan=1; shift ;;
    --only) only=${2:?--only needs a unit number}; shift 2 ;;
    --walltime) walltime=${2:?--walltime needs seconds}; shift 2 ;;
    --no-report) report=0; shift ;;
    --export) export=${2:?--export needs a folder}; shift 2 ;;
    *) echo "campaign.sh: unknown option '$1'" >&2; echo "$usage" >&2; exit 2 ;;
  esac
done
PYTHON=${PYTHON:-/usr/bin/python3}
export BUILD=${BUILD:-$ROOT/build} MPIRUN=${MPIRUN:-mpirun}
# Open MPI binds the ranks of every mpirun to cores counted from core 0: campaign tasks run side by
# side on one host (--only K by hand, or array tasks sharing a node) would all share core 0 while
# the other cores idle (measured: three 1-rank runs on core 0 of a 2-core host). Unbound, the
# kernel spreads them; a batch system's own placement (srun, a cpuset) still applies.
export OMPI_MCA_hwloc_base_binding_policy=${OMPI_MCA_hwloc_base_binding_policy:-none}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
# defaults, then the campaign's own configuration
seeds="1 2 3" cases="conventional glue33 glue48" cycles=100 seed_cycles=10 seat_cycles=10 np=2
bed_options="--sleeper" bed_command="" case_options="-time_safety 0.4" law_targets="1e3,1e4,1e5,1e6"
if [ ! -f "$dir/campaign.conf" ]; then
  if [ -n "$config" ]; then
    [ -r "$config" ] || { echo "campaign.sh: --config $config: not readable" >&2; exit 2; }
    cp "$config" "$dir/campaign.conf"
  else
    declare -p seeds cases cycles seed_cycles seat_cycles np bed_options bed_command case_options law_targets |
      sed 's/^declare -- //' >"$dir/campaign.conf"
  fi
elif [ -n "$config" ] && ! cmp -s "$config" "$dir/campaign.conf"; then
  echo "campaign.sh: $dir/campaign.conf differs from --config $config: a campaign keeps its configuration (edit $dir/campaign.conf to change it)" >&2
  exit 2
fi
# shellcheck disable=SC1091
. "$dir/campaign.conf" || { echo "campaign.sh: $dir/campaign.conf does not parse" >&2; exit 2; }
read -r -a seed_list <<<"$seeds"
read -r -a case_list <<<"$cases"
[ ${#seed_list[@]} -gt 0 ] && [ ${#case_list[@]} -gt 0 ] || { echo "campaign.sh: no seeds or no cases in $dir/campaign.conf" >&2; exit 2; }
read -r -a case_opts <<<"$case_options"
t_start=$SECONDS

log() { echo "[$(date +%H:%M:%S)] $*" | tee -a "$dir/campaign.log"; }
time_left() { [ "$walltime" -gt 0 ] && echo $((walltime - (SECONDS - t_start))) || echo 0; }
out_of_time() { [ "$walltime" -gt 0 ] && [ $((walltime - (SECONDS - t_start))) -lt 30 ]; }
# engine options that stop a run cleanly at the campaign's wall time
walltime_opts() { local left; left=$(time_left); [ "$walltime" -gt 0 ] && echo "-checkpoint_walltime $((left > 60 ? left - 30 : 30))"; }

if [ -n "$export" ]; then
  mkdir -p "$export"
  cp "$dir/campaign.conf" "$export/"
  # without progress-table rows and headers, and old-style progress lines
  grep -Ev '^ *[0-9]+ +[-+0-9.]|^ *step +time_s|^step |^repartition at' "$dir/campaign.log" >"$export/campaign.log" 2>/dev/null || true
  for f in "$dir"/seated/seed*/seat.txt "$dir"/beds/seed*/bed.txt; do
    [ -f "$f" ] || continue
    rel=${f#"$dir"/}
    mkdir -p "$export/$(dirname "$rel")"
    cp "$f" "$export/$rel"
  done
  for a in "$dir"/seated/seed*/seating/analysis "$dir"/runs/*/seed*/analysis "$dir"/report; do
    [ -d "$a" ] || continue
    rel=${a#"$dir"/}
    mkdir -p "$export/$rel"
    # figures of the report only (the runs' tables are enough to redraw theirs)
    pat=(-name '*.md' -o -name '*.csv'); [ "$rel" = report ] && pat+=(-o -name '*.png' -o -name '*.log')
    find "$a" -maxdepth 3 -type f \( "${pat[@]}" \) -print0 |
      while IFS= read -r -d '' f; do mkdir -p "$export/$rel/$(dirname "${f#"$a"/}")"; cp "$f" "$export/$rel/${f#"$a"/}"; done
  done
  for f in "$dir"/runs/*/seed*/case.txt; do [ -f "$f" ] && { rel=${f#"$dir"/}; mkdir -p "$export/$(dirname "$rel")"; cp "$f" "$export/$rel"; }; done
  echo "campaign.sh: exported $dir to $export ($(du -sh "$export" | cut -f1))"
  exit 0
fi
# cycles_of CASE SEED: case_cycles_<case> if set, else cycles (first seed) or seed_cycles
cycles_of() {
  local v=case_cycles_$1
  if [ -n "${!v:-}" ]; then echo "${!v}"; elif [ "$2" = "${seed_list[0]}" ]; then echo "$cycles"; else echo "$seed_cycles"; fi
}
# runs_on CASE SEED: is SEED among case_seeds_<case> (default: every seed)?
runs_on() { local v=case_seeds_$1; [ -z "${!v:-}" ] || [[ " ${!v} " == *" $2 "* ]]; }
for c in "${case_list[@]}"; do
  v=case_cycles_$c
  [ -z "${!v:-}" ] || [[ ${!v} =~ ^[1-9][0-9]*$ ]] || { echo "campaign.sh: $v=${!v}: not a positive cycle count" >&2; exit 2; }
  v=case_seeds_$c
  for s in ${!v:-}; do
    [[ " $seeds " == *" $s "* ]] || { echo "campaign.sh: $v names seed $s, which is not in seeds=\"$seeds\"" >&2; exit 2; }
  done
done
# units: case x seed, first seed first (its long runs), then the report
units=()
for s in "${seed_list[@]}"; do for c in "${case_list[@]}"; do runs_on "$c" "$s" && units+=("$c:$s"); done; done
n_units=${#units[@]}
if [ "$plan" = 1 ]; then
  for k in "${!units[@]}"; do echo "$k ${units[$k]%%:*} seed ${units[$k]#*:} ($(cycles_of "${units[$k]%%:*}" "${units[$k]#*:}") cycles)"; done
  echo "$n_units report"
  exit 0
fi

run_dir() { echo "$dir/runs/$1/seed$2"; }
# cycles a run has done (its series' last train_cycle, capped at its target)
cycles_done() {
  local d=$1
  if [ ! -f "$d/series.h5" ]; then echo 0; return; fi
  "$PYTHON" - "$d/series.h5" <<'PY' 2>/dev/null || echo 0
import sys, h5py, numpy as np
c = h5py.File(sys.argv[1], "r")["train_cycle"][...]
c = c[np.isfinite(c)]
print(int(max(0, c.max())) if len(c) else 0)
PY
}
run_finished() { grep -qs "^train load: $2 cycles done" "$1/run.log"; }

progress() {
  local done_cycles=0 all_cycles=0 line="" k c s n d got
  for k in "${!units[@]}"; do
    c=${units[$k]%%:*} s=${units[$k]#*:} n=$(cycles_of "$c" "$s") d=$(run_dir "$c" "$s")
    if run_finished "$d" "$n"; then got=$n; else got=$(cycles_done "$d"); [ "$got" -gt "$n" ] && got=$n; fi
    done_cycles=$((done_cycles + got)) all_cycles=$((all_cycles + n))
    line+=" $c/seed$s $got/$n;"
  done
  log "progress: $done_cycles of $all_cycles cycles ($((100 * done_cycles / all_cycles)) %):$line"
}

# bed and seating of one seed, under the seed's lock (array tasks of one seed take turns)
prepare_seed() {
  local s=$1 bed=$dir/beds/seed$1 seated=$dir/seated/seed$1 rc=0
  mkdir -p "$dir/locks"
  exec 9>"$dir/locks/seed$s.lock"
  flock 9
  if [ ! -f "$bed/bed.txt" ]; then
    log "bed seed $s: preparing $bed"
    local t0=$SECONDS
    if [ -n "$bed_command" ]; then
      bash -c "$bed_command" _ "$bed" "$s" "$np" >>"$dir/campaign.log" 2>&1; rc=$?
    else
      # shellcheck disable=SC2086
      bash "$ROOT/scripts/prepare_bed.sh" "$bed" $bed_options --seed "$s" --np "$np" >>"$dir/campaign.log" 2>&1; rc=$?
    fi
    log "bed seed $s: exit $rc after $((SECONDS - t0)) s"
    [ $rc -eq 0 ] && [ -f "$bed/bed.txt" ] || { flock -u 9; return 1; }
  fi
  if [ "$seat_cycles" -gt 0 ] && [ ! -f "$seated/seat.txt" ]; then
    out_of_time && { flock -u 9; return 3; }
    log "seating seed $s: $seat_cycles cycles"
    local t0=$SECONDS
    # shellcheck disable=SC2046
    bash "$ROOT/scripts/seat_bed.sh" "$bed" "$seated" --cycles "$seat_cycles" --np "$np" -- "${case_opts[@]}" $(walltime_opts) \
      >>"$dir/campaign.log" 2>&1; rc=$?
    log "seating seed $s: exit $rc after $((SECONDS - t0)) s"
    if [ ! -f "$seated/seat.txt" ]; then flock -u 9; stopped_by_clock "$seated/seating/run.log" && return 3; return 1; fi
  fi
  flock -u 9
}
stopped_by_clock() { grep -Eqs '^(wall-clock limit reached|termination signal) at step [0-9]+: writing checkpoint' "$1"; }
bed_of() { if [ "$seat_cycles" -gt 0 ]; then echo "$dir/seated/seed$1"; else echo "$dir/beds/seed$1"; fi; }

# one case x seed; 0 = finished, 3 = stopped by the wall clock, else failed
run_unit() {
  local c=${1%%:*} s=${1#*:} n d file file_var opts_var extra=() restart=() rc
  n=$(cycles_of "$c" "$s") d=$(run_dir "$c" "$s")
  run_finished "$d" "$n" && return 0
  out_of_time && return 3
  prepare_seed "$s" || return $?
  file_var=case_file_$c opts_var=case_options_$c
  file=${!file_var:-$c}
  read -r -a extra <<<"${!opts_var:-}"
  if [ -f "$d/checkpoint.h5" ]; then
    restart=(-checkpoint_restart "$d/checkpoint.h5")
    log "run $c seed $s: continuing from its checkpoint ($(cycles_done "$d") of $n cycles)"
  else
    rm -rf "$d"
    log "run $c seed $s: starting, $n cycles"
  fi
  mkdir -p "$(dirname "$d")"
  local t0=$SECONDS
  # shellcheck disable=SC2046
  bash "$ROOT/scripts/run_case.sh" "$file" "$(bed_of "$s")" "$d" --np "$np" --cycles "$n" -- "${case_opts[@]}" "${extra[@]}" \
    $(walltime_opts) "${restart[@]}" >>"$dir/campaign.log" 2>&1; rc=$?
  log "run $c seed $s: exit $rc after $((SECONDS - t0)) s"
  if run_finished "$d" "$n"; then
    "$PYTHON" "$ROOT/postproc/cycle_analysis.py" "$d" --label "$c seed $s" >/dev/null 2>>"$dir/campaign.log" ||
      log "run $c seed $s: cycle_analysis.py failed"
    return 0
  fi
  stopped_by_clock "$d/run.log" && return 3
  return 1
}

make_report() {
  local r=$dir/report first=${seed_list[0]} args=() c s have=()
  mkdir -p "$r"
  for c in "${case_list[@]}"; do
    run_finished "$(run_dir "$c" "$first")" "$(cycles_of "$c" "$first")" && args+=("$c=$(run_dir "$c" "$first")")
  done
  if [ ${#args[@]} -gt 0 ]; then
    "$PYTHON" "$ROOT/postproc/compare_cases.py" "${args[@]}" --out "$r/compare_seed$first" >"$r/compare.log" 2>&1 ||
      log "report: compare_cases.py failed (see $r/compare.log)"
  fi
  "$PYTHON" "$ROOT/postproc/score_reproduction.py" "$dir/runs" --out "$r/score" --cycles "$seed_cycles" >"$r/score.log" 2>&1 ||
    log "report: score_reproduction.py: $(tail -n 1 "$r/score.log")"
  for c in "${case_list[@]}"; do
    have=()
    for s in "${seed_list[@]}"; do
      run_finished "$(run_dir "$c" "$s")" "$(cycles_of "$c" "$s")" && have+=("$(run_dir "$c" "$s")")
    done
    [ ${#have[@]} -gt 0 ] || continue
    # every seed over the cycles they share, and the first seed alone over all of its cycles
    "$PYTHON" "$ROOT/postproc/settlement_laws.py" "${have[@]}" --out "$r/laws/$c" --label "$c, ${#have[@]} seed(s)" \
      --targets "$law_targets" >"$r/laws_$c.log" 2>&1 || log "report: settlement_laws.py $c: $(tail -n 1 "$r/laws_$c.log")"
    if [ ${#have[@]} -gt 1 ]; then
      "$PYTHON" "$ROOT/postproc/settlement_laws.py" "${have[0]}" --out "$r/laws/${c}_seed$first" --label "$c, seed $first" \
        --targets "$law_targets" >>"$r/laws_$c.log" 2>&1 || true
    fi
  done
  log "report: $r (compare_seed$first/summary.md, score/score.md, laws/<case>/settlement_laws.md)"
}

log "campaign $dir: ${#seed_list[@]} seed(s) x ${#case_list[@]} case(s) ($cases), $cycles cycles (first seed) / $seed_cycles (others), seating $seat_cycles, $np ranks$([ "$walltime" -gt 0 ] && echo ", wall time $walltime s")"
if [ -n "$only" ]; then
  [[ $only =~ ^[0-9]+$ ]] && [ "$only" -le "$n_units" ] || { echo "campaign.sh: --only $only: units are 0..$n_units (see --plan)" >&2; exit 2; }
  if [ "$only" -eq "$n_units" ]; then make_report; exit 0; fi
  run_unit "${units[$only]}"; rc=$?
  progress
  exit $rc
fi
failed=0 stopped=0
for u in "${units[@]}"; do
  run_unit "$u"; rc=$?
  case $rc in
    0) ;;
    3) stopped=1; log "wall time reached: stopping; run the same command to continue"; break ;;
    *) failed=$((failed + 1)); log "unit $u failed (exit $rc): see $dir/campaign.log; the others go on" ;;
  esac
  progress
done
[ "$report" = 1 ] && [ $stopped = 0 ] && make_report
progress
[ $failed -eq 0 ] && [ $stopped -eq 0 ] && log "campaign complete"
[ $failed -eq 0 ] || exit 1
[ $stopped -eq 0 ] || exit 3
exit 0
