#!/usr/bin/env bash
# The load-case scripts and the analyses end to end (issue 5, docs/load_cases.md): a small bed of
# 432 spheres under a 1 kg sleeper (the scene of mpi_tests/comm/test_load_case.cpp) is prepared,
# described by a hand-written bed.opts, and run as the three cases of inputs/box/ through
# scripts/run_case.sh (2 ranks), shortened by command-line options: the train load scaled to the
# sleeper and sped up (cycles of 24.4 ms), ramp and hold of 5 ms, 2 cycles, a snapshot every 5000
# steps. Then postproc/cycle_analysis.py and postproc/face_maps.py on each case and
# postproc/compare_cases.py on the three. Checks: every case ends after its cycles, every figure
# and table is written and not empty, the tables hold every cycle and every row of spec §10, and
# run_case.sh refuses a folder that already holds a case. Then postproc/accuracy_vs_speed.py on the
# same bed with three variants: its table and Pareto plot are written, and switching energy
# tracking or per-contact output off leaves the trajectory bitwise unchanged.
#
#   bash test_postproc.sh <path/to/ballast_dem> [work_dir]
set -u
. "$(dirname "$0")/common.sh"
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
PY=${DEM_H5PY_PYTHON:-/usr/bin/python3}
export BUILD MPIRUN
BUILD=$(dirname "$BIN")
(cd "$WORK" && rm -rf bed conventional glue33 glue48 summary glue48_as_conventional glue48_as_33)
mkdir -p "$WORK/bed"
scene=(-input_generate lattice -input_lattice 12,6,6 -input_spacing 0.0105 -input_origin 0.00525,0.00525,0.006
       -input_radius_min 0.0035 -input_radius_max 0.005 -input_jitter 0.0003 -input_seed 3 -input_density 2650
       -box_lo 0,0,0 -box_hi 0.126,0.063,0.2 -contact_kn 5e5 -contact_ks 3.3e5 -contact_friction 0.5
       -sleeper_enable -sleeper_center 0.063,0.0315,0.085 -sleeper_size 0.04,0.063,0.03 -sleeper_mass 1 -sleeper_free z)
"$MPIRUN" -np 2 "$BIN" "${scene[@]}" -sleeper_force 0,0,-10 -contact_damping_ratio 0.3 -time_local_damping 0.3 -time_steps 40000 \
  -output_dir "$WORK/bed/settle" -output_snapshots false -checkpoint_file "$WORK/bed/bed.h5" >"$WORK/bed.log" 2>&1
check bed_prepared test -s "$WORK/bed/bed.h5"
cat >"$WORK/bed/bed.opts" <<OPTS
-checkpoint_restart $WORK/bed/bed.h5
-box_lo 0,0,0
-box_hi 0.126,0.063,0.2
-contact_kn 5e5
-contact_ks 3.3e5
-sleeper_enable
-sleeper_size 0.04,0.063,0.03
-sleeper_mass 1
-sleeper_free z
OPTS
short=(-train_axle_load 2000 -train_fconst 100 -train_speed 250 -train_ramp 0.005 -train_hold 0.005
       -output_snapshot_every 5000 -output_series_every 200 -output_progress_every 0)
for c in conventional glue33 glue48; do
  bash "$ROOT/scripts/run_case.sh" "$c" "$WORK/bed" "$WORK/$c" --np 2 --cycles 2 -- "${short[@]}" >"$WORK/$c.log" 2>&1
  check "${c}_ran" test $? = 0
  check "${c}_ended_after_its_cycles" grep -q "^train load: 2 cycles done" "$WORK/$c/run.log"
  "$PY" "$ROOT/postproc/cycle_analysis.py" "$WORK/$c" >"$WORK/$c.cycles.log" 2>&1
  check "${c}_cycle_analysis" test $? = 0
  check "${c}_cycle_table_has_both_cycles" test "$(grep -c '^[0-9]' "$WORK/$c/analysis/cycles.csv")" = 2
  # the shares figure shows the last cycle too (2 is not a report cycle; it had 1 bar, issue 20)
  check "${c}_shares_figure_has_the_last_cycle" "$PY" -c "import sys; sys.path.insert(0, '$ROOT/postproc'); import cycle_analysis as ca
rows = ca.analyse(ca.read_series('$WORK/$c'))
sys.exit(0 if [r['cycle'] for r in ca.report_rows(rows)] == [1, 2] else 1)"
  "$PY" "$ROOT/postproc/face_maps.py" "$WORK/$c" >"$WORK/$c.faces.log" 2>&1
  check "${c}_face_maps" test $? = 0
  for png in energy_series shares contacts settlement contact_points face_energy velocity; do
    check "${c}_${png}_png" test -s "$WORK/$c/analysis/$png.png"
  done
done
"$PY" "$ROOT/postproc/compare_cases.py" "$WORK/conventional" "$WORK/glue33" "$WORK/glue48" --out "$WORK/summary" >"$WORK/summary.log" 2>&1
check compare_cases test $? = 0
for f in summary.md summary.csv compare_energy.png compare_contacts.png compare_settlement.png; do
  check "summary_$f" test -s "$WORK/summary/$f"
done
# Every §10 row (the script's 29 rows; the table says how many match).
check summary_has_every_row test "$(grep -c '^| ' "$WORK/summary/summary.md")" -ge 30
check summary_counts_matches grep -Eq '^[0-9]+ of 29 match\.$' "$WORK/summary/summary.md"
# The accuracy-vs-speed driver (issue 6) on the same bed: the default run, energy tracking off and
# per-contact output off. Neither bookkeeping switch may change the trajectory by one bit.
(cd "$WORK" && rm -rf avs)
"$PY" "$ROOT/postproc/accuracy_vs_speed.py" run "$WORK/avs" --bed "$WORK/bed" --np 2 --jobs 1 --cycles 2 --scale 1 \
  --only base,track_off,output_off --case-options "${short[*]}" >"$WORK/avs.log" 2>&1
check accuracy_vs_speed_ran test $? = 0
for f in accuracy_vs_speed.md accuracy_vs_speed.csv pareto.png; do
  check "accuracy_vs_speed_$f" test -s "$WORK/avs/$f"
done
check accuracy_vs_speed_has_three_rows test "$(grep -c '^| [a-z]' "$WORK/avs/accuracy_vs_speed.md")" = 4
bitwise() { "$PY" -c "import csv,sys; r={x['variant']: x for x in csv.DictReader(open(sys.argv[1]))}; sys.exit(r[sys.argv[2]]['bitwise_as_reference'] != 'yes')" "$WORK/avs/accuracy_vs_speed.csv" "$1"; }
check tracking_off_leaves_the_trajectory_bitwise bitwise track_off
check output_off_leaves_the_trajectory_bitwise bitwise output_off
bash "$ROOT/scripts/run_case.sh" glue48 "$WORK/bed" "$WORK/glue48" --np 1 >"$WORK/refused.log" 2>&1
check run_case_refuses_a_used_folder grep -q "already holds a case" "$WORK/refused.log"

# Provenance (issue 20): series.h5, every snapshot and the checkpoint carry the options as run, the
# code version, ranks, host and date; a restart of the bonded glue-48 case with other glue options
# (conventional.opts: -bond_model none; -glue_amount 33) is refused naming both values.
check provenance_in_every_h5 "$PY" - "$WORK/glue48" <<'PY'
import glob, sys, h5py
files = [f"{sys.argv[1]}/series.h5", f"{sys.argv[1]}/checkpoint.h5"] + sorted(glob.glob(f"{sys.argv[1]}/snap_*.h5"))
ok = True
for p in files:
    a = h5py.File(p, "r").attrs
    ok &= a["provenance_version"].decode().startswith("ballastdem ") and a["provenance_ranks"] == 2
    ok &= b"-glue_amount 48" in a["provenance_options"] and len(a["provenance_date"]) == 20 and len(a["provenance_host"]) > 0
print(len(files), "files", ok)
sys.exit(0 if ok else 1)
PY
# A prepared bed can be moved or shared: run_case.sh reads BED_DIR/bed.h5 whatever bed.opts says
# (before, bed.opts's absolute path sent a moved bed's cases to the old folder, issue 20).
rm -rf "$WORK/moved_bed" "$WORK/moved_case"
cp -r "$WORK/bed" "$WORK/moved_bed"
sed -i 's#^-checkpoint_restart .*#-checkpoint_restart /nonexistent/bed.h5#' "$WORK/moved_bed/bed.opts"
bash "$ROOT/scripts/run_case.sh" conventional "$WORK/moved_bed" "$WORK/moved_case" --np 2 --cycles 2 -- "${short[@]}" \
  >"$WORK/moved.log" 2>&1
check moved_bed_runs test $? = 0
check moved_bed_gives_the_same_series cmp -s "$WORK/conventional/series.csv" "$WORK/moved_case/series.csv"
check case_wall_time_summed grep -q "the case's 1 run(s) took" "$WORK/moved_case/case.txt"
bash "$ROOT/scripts/run_case.sh" conventional "$WORK/bed" "$WORK/glue48_as_conventional" --np 1 -- "${short[@]}" \
  -checkpoint_restart "$WORK/glue48/checkpoint.h5" >"$WORK/contradiction1.log" 2>&1
check restart_with_bond_model_none_refused grep -q "Option -bond_model none: the checkpoint .* holds a bonded bed" "$WORK/contradiction1.log"
bash "$ROOT/scripts/run_case.sh" glue48 "$WORK/bed" "$WORK/glue48_as_33" --np 1 -- "${short[@]}" -glue_amount 33 \
  -checkpoint_restart "$WORK/glue48/checkpoint.h5" >"$WORK/contradiction2.log" 2>&1
check restart_with_other_glue_amount_refused grep -q "Option -glue_amount 33: the checkpoint .* was bonded with -glue_amount 48" "$WORK/contradiction2.log"
echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
