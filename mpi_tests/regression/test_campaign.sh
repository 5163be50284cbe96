#!/usr/bin/env bash
# The campaign command end to end (issue 19): scripts/campaign.sh on a small scene — 2 bed seeds of
# 432 spheres under a 1 kg sleeper (the scene of test_postproc.sh, one lattice jitter seed per bed
# seed), seated by 2 conventional cycles (scripts/seat_bed.sh), cases conventional and glue48, 3
# cycles on the first seed and 4 on the second, the short train load of test_postproc.sh (its 50 ms ramp). The
# campaign is killed (SIGKILL, the whole process group) once a run has written a checkpoint and
# then run again with the same command. Checks: the second run continues the killed run from its
# checkpoint and finishes every unit; the killed-and-continued run ends bit for bit where an
# uninterrupted run_case.sh of the same case ends (checkpoint_tool.py compare); a third run does no
# engine work; the seating's per-cycle settlement table and every report exist (comparison table,
# the scoring over both seeds, settlement laws per case); progress lines are printed; --plan lists
# the units; the seated bed's cases start at f(0) without a ramp and continue their settlement peak
# columns; --export copies the tables and reports and no HDF5 file.
#
#   bash test_campaign.sh <path/to/ballast_dem> [work_dir]
set -u
. "$(dirname "$0")/common.sh"
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
PY=${DEM_H5PY_PYTHON:-/usr/bin/python3}
export BUILD MPIRUN PYTHON=$PY
BUILD=$(dirname "$BIN")
(cd "$WORK" && rm -rf camp ref camp.conf)
cat >"$WORK/make_bed.sh" <<'BED'
# bed_command of the test campaign: BED_DIR SEED NP
set -e
bed=$1 seed=$2 np=$3
mkdir -p "$bed"
"$MPIRUN" -np "$np" "$BIN" -input_generate lattice -input_lattice 12,6,6 -input_spacing 0.0105 -input_origin 0.00525,0.00525,0.006 \
  -input_radius_min 0.0035 -input_radius_max 0.005 -input_jitter 0.0003 -input_seed "$((seed + 2))" -input_density 2650 \
  -box_lo 0,0,0 -box_hi 0.126,0.063,0.2 -contact_kn 5e5 -contact_ks 3.3e5 -contact_friction 0.5 \
  -sleeper_enable -sleeper_center 0.063,0.0315,0.085 -sleeper_size 0.04,0.063,0.03 -sleeper_mass 1 -sleeper_free z \
  -sleeper_force 0,0,-10 -contact_damping_ratio 0.3 -time_local_damping 0.3 -time_steps 40000 \
  -output_dir "$bed/settle" -output_snapshots false -checkpoint_file "$bed/bed.h5" >"$bed/settle.log" 2>&1
printf '%s\n' "-checkpoint_restart $bed/bed.h5" "-box_lo 0,0,0" "-box_hi 0.126,0.063,0.2" "-contact_kn 5e5" "-contact_ks 3.3e5" \
  "-glue_bed_top 0.0541" "-sleeper_enable" "-sleeper_size 0.04,0.063,0.03" "-sleeper_mass 1" "-sleeper_free z" >"$bed/bed.opts"
echo "test bed, seed $seed" >"$bed/bed.txt"
BED
export BIN
short="-train_axle_load 2000 -train_fconst 100 -train_speed 250 -train_hold 0.005 -output_snapshot_every 5000 -output_series_every 200 -output_progress_every 0 -checkpoint_every 4000"
cat >"$WORK/camp.conf" <<CONF
seeds="1 2"
cases="conventional glue33 glue48"
cycles=5
seed_cycles=4
seat_cycles=2
np=2
bed_command='bash $WORK/make_bed.sh "\$1" "\$2" "\$3"'
case_options="$short"
law_targets="1e2,1e3"
CONF

bash "$ROOT/scripts/campaign.sh" "$WORK/camp" --config "$WORK/camp.conf" --plan >"$WORK/plan.log" 2>&1
check plan_lists_units_and_report test "$(wc -l <"$WORK/plan.log")" = 7
# Per-case cycles and seeds (a long run of one case on the first seed only), and a seed list that
# names a seed the campaign does not have, in plans of their own.
{ cat "$WORK/camp.conf"; printf '%s\n' 'cases="$cases conventional_long"' 'case_file_conventional_long=conventional' \
    'case_cycles_conventional_long=40' 'case_seeds_conventional_long=1'; } >"$WORK/long.conf"
rm -rf "$WORK/long" "$WORK/badseed"
bash "$ROOT/scripts/campaign.sh" "$WORK/long" --config "$WORK/long.conf" --plan >"$WORK/long_plan.log" 2>&1
check plan_per_case_cycles_and_seeds bash -c "grep -q '^3 conventional_long seed 1 (40 cycles)$' '$WORK/long_plan.log' &&
  ! grep -q 'conventional_long seed 2' '$WORK/long_plan.log' && test \$(wc -l <'$WORK/long_plan.log') = 8"
{ cat "$WORK/camp.conf"; echo 'case_seeds_glue48="1 7"'; } >"$WORK/badseed.conf"
bash "$ROOT/scripts/campaign.sh" "$WORK/badseed" --config "$WORK/badseed.conf" --plan >"$WORK/badseed.log" 2>&1
rc_badseed=$?
check plan_refuses_unknown_seed bash -c "[ $rc_badseed = 2 ] && grep -q 'case_seeds_glue48 names seed 7' '$WORK/badseed.log'"

# first attempt: killed once glue48 seed 1 has a checkpoint
kill_group_when "$WORK/camp/runs/glue48/seed1/checkpoint.h5" 120 "$WORK/run1.log" \
  bash "$ROOT/scripts/campaign.sh" "$WORK/camp" --config "$WORK/camp.conf"
check killed_mid_run bash -c "! grep -qs '^train load: 5 cycles done' '$WORK/camp/runs/glue48/seed1/run.log'"

bash "$ROOT/scripts/campaign.sh" "$WORK/camp" >"$WORK/run2.log" 2>&1
check resumed_campaign_completes test $? = 0
check resumed_from_checkpoint grep -q "run glue48 seed 1: continuing from its checkpoint" "$WORK/camp/campaign.log"
check campaign_complete grep -q "campaign complete" "$WORK/run2.log"
check progress_printed grep -q "progress: 27 of 27 cycles (100 %)" "$WORK/run2.log"
for u in conventional/seed1 glue48/seed1 conventional/seed2 glue48/seed2; do
  check "finished_$(echo "$u" | tr / _)" test -s "$WORK/camp/runs/$u/analysis/cycles.csv"
done
check seating_table test -s "$WORK/camp/seated/seed1/seat.txt"
check seat_opts_start_at_f0 grep -q "^-train_ramp 0" "$WORK/camp/seated/seed2/seat.opts"

# the same case uninterrupted, outside the campaign
bash "$ROOT/scripts/run_case.sh" glue48 "$WORK/camp/seated/seed1" "$WORK/ref" --np 2 --cycles 5 -- $short >"$WORK/ref.log" 2>&1
check reference_ran test $? = 0
check killed_and_continued_run_is_bitwise_the_uninterrupted_one \
  "$PY" "$HERE/checkpoint_tool.py" compare "$WORK/ref/checkpoint.h5" "$WORK/camp/runs/glue48/seed1/checkpoint.h5"
# the peak columns continue across the restart: every cycle's peak the same as the uninterrupted run's
check settlement_peaks_continue_across_the_restart "$PY" - "$WORK/ref/analysis" "$WORK/camp/runs/glue48/seed1/analysis/cycles.csv" "$ROOT" "$WORK/ref" <<'PY'
import csv, subprocess, sys
subprocess.run([sys.executable, sys.argv[3] + "/postproc/cycle_analysis.py", sys.argv[4], "--no-plots"], check=True, capture_output=True)
a = list(csv.DictReader(open(sys.argv[1] + "/cycles.csv")))
b = list(csv.DictReader(open(sys.argv[2])))
keys = ("settlement", "settlement_peak", "resilient_settlement")
print([[r[k] for k in keys] for r in a])
sys.exit(0 if len(a) == 5 and all(x[k] == y[k] for x, y in zip(a, b) for k in keys) and all(float(r["resilient_settlement"]) > 0 for r in a) else 1)
PY
# a case from the seated bed starts under f(0) = f(T): its first row carries the seating's load
check case_starts_at_f0 "$PY" - "$WORK/ref/series.h5" "$WORK/camp/seated/seed1/seating/series.h5" <<'PY'
import sys, h5py
a = h5py.File(sys.argv[1], "r")["sleeper_applied_force_z"][0]
b = h5py.File(sys.argv[2], "r")["sleeper_applied_force_z"][-1]
print(a, b)
sys.exit(0 if abs(a - b) <= 1e-9 * abs(b) and a < 0 else 1)
PY

for f in compare_seed1/summary.md score/score.md score/forces.csv laws/conventional/settlement_laws.md laws/glue48/settlement_laws.png laws/glue48_seed1/settlement_laws.md; do
  check "report_$(basename "$(dirname "$f")")_$(basename "$f")" test -s "$WORK/camp/report/$f"
done
check score_over_two_seeds grep -q "scored over 2 bed seed(s)" "$WORK/camp/report/score/score.md"

t0=$SECONDS
bash "$ROOT/scripts/campaign.sh" "$WORK/camp" --no-report >"$WORK/run3.log" 2>&1
check rerun_of_finished_campaign_succeeds test $? = 0
check rerun_does_no_engine_work bash -c "! grep -q 'starting\|continuing\|preparing\|seating seed' '$WORK/run3.log'"
# --export: what must survive the machine, without snapshots, checkpoints or series files
rm -rf "$WORK/export"
bash "$ROOT/scripts/campaign.sh" "$WORK/camp" --export "$WORK/export" >"$WORK/export.log" 2>&1
check export_ran test $? = 0
check export_has_tables_and_report bash -c "test -s '$WORK/export/campaign.conf' && test -s '$WORK/export/runs/glue48/seed1/analysis/cycles.csv' && test -s '$WORK/export/report/score/score.md' && test -s '$WORK/export/seated/seed1/seat.txt'"
check export_has_no_h5 test -z "$(find "$WORK/export" -name '*.h5')"
echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
