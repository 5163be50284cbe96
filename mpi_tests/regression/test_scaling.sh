#!/usr/bin/env bash
# The scaling script (scripts/scaling_track.sh, docs/scaling.md) end to end on a tiny periodic
# track: scenes generated and prepared, strong and weak runs on 1 and 2 ranks, the bitwise check
# against 4 ranks, the S1 comparison, and its report with every table row.
#
#   bash test_scaling.sh <path/to/ballast_dem> [work_dir]
set -u
. "$(dirname "$0")/common.sh"
ROOT=$(readlink -f "$(dirname "$0")/../..")
rm -rf "$WORK/study"
BUILD=$(dirname "$BIN") NPS="1 2" CHECK_NP=4 REPS=1 STRONG=3 WEAK_PER_RANK=2 STEPS=200 PREP_STEPS=3000 PREP_GRAVITY=-400 S1_STEPS=200 SEAT=50 \
  TRACK_ARGS="--sleeper-size 0.2,0.4,0.06 --depth-under 0.06 --shoulder 0.1 --radius 12mm,15mm" MPIRUN="$MPIRUN" \
  timeout 500 bash "$ROOT/scripts/scaling_track.sh" "$WORK/study" >"$WORK/study.log" 2>&1
check script_exits_0 test $? = 0
R=$WORK/study/scaling.md
check report_written test -s "$R"
check strong_rows grep -qE "^\| 2 \| [0-9.]+ \| [0-9.]+ \| [0-9.]+ \| [0-9]+ % \|$" "$R"
check weak_rows grep -qE "^\| 2 \| 4 \| [0-9]+ \| [0-9.]+ \| [0-9.]+ \| [0-9]+ % \|$" "$R"
check bitwise_on_1_2_4_ranks grep -q "and 4 ranks (oversubscribed, untimed): \*\*identical\*\*" "$R"
# S1 needs ../shared/bench beside the repository: the ratio when it is there, the note otherwise.
if [[ -f $ROOT/../shared/bench/particles_S1.txt ]]; then check s1_ratio grep -qE "ratio [0-9.]+\.$" "$R"
else check s1_skipped_with_note grep -q "scene S1 not run" "$R"; fi
check every_run_in_csv test "$(wc -l <"$WORK/study/runs.csv")" = 6
check log_view_kept grep -q "Event Stage" "$WORK/study/logs/strong_strong_np2_r1.txt"
echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
