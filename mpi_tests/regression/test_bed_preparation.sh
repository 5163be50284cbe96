#!/usr/bin/env bash
# Bed preparation end to end (issue 4, docs/stones.md): scripts/prepare_bed.sh builds templates,
# inserts a graded bed of 10-pebble stones into a 0.3 x 0.175 x 0.25 m box (a quarter of the
# paper's footprint, 0.15 m of ballast) and settles it on 2 ranks until E_kin < 1e-6 of its
# potential energy. Checks: it comes to rest; the interior porosity (docs/stones.md) lies in the
# issue's 0.38-0.45; the same seed on 1 rank gives the same stone file and a bitwise identical
# prepared bed; another seed gives another stone file; a preparation killed midway and run again
# ends with the same bed bit for bit; a load case starts from the prepared bed; the offline
# partition study of the bed gives the decomposition the engine runs with.
#
#   bash test_bed_preparation.sh <path/to/ballast_dem> [work_dir]
set -u
. "$(dirname "$0")/common.sh"
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
PY=${DEM_H5PY_PYTHON:-/usr/bin/python3}
export BUILD
BUILD=$(dirname "$BIN")
export MPIRUN
(cd "$WORK" && rm -rf np2 np1 seed2 killed)
box=(--box 0.3,0.175,0.25 --bed-height 0.15)

bash "$ROOT/scripts/prepare_bed.sh" "$WORK/np2" "${box[@]}" --np 2 --seed 1 --prep-safety 0.4 >"$WORK/np2.log" 2>&1
check prepared_on_2_ranks test $? = 0
check at_rest grep -q "^bed at rest" "$WORK/np2/settle.log"
porosity=$(sed -n 's/.*interior ([^)]*) porosity \([0-9.]*\).*/\1/p' "$WORK/np2/settle.log" | tail -1)
echo "interior porosity: ${porosity:-none}"
check interior_porosity_in_range python3 -c "import sys; p = float('${porosity:-nan}'); sys.exit(0 if 0.38 <= p <= 0.45 else 1)"

bash "$ROOT/scripts/prepare_bed.sh" "$WORK/np1" "${box[@]}" --np 1 --seed 1 --prep-safety 0.4 >"$WORK/np1.log" 2>&1
check prepared_on_1_rank test $? = 0
# The template lines name each run's own folder; every other line must be the same.
check same_seed_same_stone_file cmp -s <(grep -v '^template ' "$WORK/np1/stones.txt") <(grep -v '^template ' "$WORK/np2/stones.txt")
check same_seed_same_bed_on_1_and_2_ranks "$PY" "$HERE/checkpoint_tool.py" compare "$WORK/np1/bed.h5" "$WORK/np2/bed.h5"
check same_rest_line test "$(grep '^bed at rest' "$WORK/np1/settle.log")" = "$(grep '^bed at rest' "$WORK/np2/settle.log")"

# Resumable (issue 19): a preparation killed (SIGKILL, its whole process group) after its first
# periodic bed.h5 is run again with the same command and ends with the same bed, bit for bit; a
# finished bed is kept.
kill_group_when "$WORK/killed/bed.h5" 300 "$WORK/killed1.log" \
  bash "$ROOT/scripts/prepare_bed.sh" "$WORK/killed" "${box[@]}" --np 2 --seed 1 --prep-safety 0.4 --checkpoint-every 20000
check killed_before_rest bash -c "! grep -qs '^bed at rest' '$WORK/killed/settle.log'"
bash "$ROOT/scripts/prepare_bed.sh" "$WORK/killed" "${box[@]}" --np 2 --seed 1 --prep-safety 0.4 --checkpoint-every 20000 \
  >"$WORK/killed2.log" 2>&1
check resumed_preparation_ran test $? = 0
check resumed_from_bed_h5 grep -q "resuming the settling from" "$WORK/killed2.log"
check resumed_bed_is_the_uninterrupted_one "$PY" "$HERE/checkpoint_tool.py" compare "$WORK/np2/bed.h5" "$WORK/killed/bed.h5"
check resumed_bed_opts_the_same cmp -s <(grep -v checkpoint_restart "$WORK/np2/bed.opts") <(grep -v checkpoint_restart "$WORK/killed/bed.opts")
bash "$ROOT/scripts/prepare_bed.sh" "$WORK/killed" "${box[@]}" --np 2 --seed 1 >"$WORK/killed3.log" 2>&1
check finished_bed_is_kept grep -q "holds a prepared bed already" "$WORK/killed3.log"

mkdir -p "$WORK/seed2"
"$BUILD/ballast_bed" --template-dir "$WORK/np2/templates" --bed-height 0.15 --box-hi 0.3,0.175,0.25 --fill-height 0.27 \
  --seed 2 --out "$WORK/seed2/stones.txt" >"$WORK/seed2.log" 2>&1
check other_seed_other_stone_file bash -c "! cmp -s <(grep -v '^template ' '$WORK/seed2/stones.txt') <(grep -v '^template ' '$WORK/np2/stones.txt')"

# A load case starts from the prepared bed (here: 2000 more steps under the same settings).
"$MPIRUN" -np 2 "$BIN" -checkpoint_restart "$WORK/np2/bed.h5" -box_lo 0,0,0 -box_hi 0.3,0.175,0.28 \
  -contact_kn 5e7 -contact_ks 3.3e7 -contact_damping_ratio 0.3 -time_local_damping 0.1 \
  -time_steps "$(( $("$PY" "$HERE/checkpoint_tool.py" step "$WORK/np2/bed.h5") + 2000 ))" \
  -output_dir "$WORK/np2/case" -output_series_every 1 -output_snapshots false -checkpoint_at_end false >"$WORK/case.log" 2>&1
check load_case_restarts_from_the_bed test $? = 0
# The bed settled at -time_safety 0.4 (--prep-safety); the case runs at the default 0.2 from its
# first step: its time step is 0.2 x the f = 1 estimate stored in the bed, not the bed's own step.
check load_case_takes_its_own_safety_factor "$PY" - "$WORK/np2/bed.h5" "$WORK/np2/case/series.csv" <<'PY'
import csv, sys, h5py
a = h5py.File(sys.argv[1], "r").attrs
rows = list(csv.DictReader(open(sys.argv[2])))
print(f"bed: dt_next {a['dt_next']:.6e} s, f = 1 estimate {a['dt_estimate']:.6e} s; case: dt {float(rows[0]['dt']):.6e} s")
ok = a["dt_next"] == 0.4 * a["dt_estimate"] and float(rows[0]["dt"]) == 0.2 * a["dt_estimate"]
sys.exit(0 if ok else 1)
PY
# The offline partition study (ballast_partition --checkpoint, docs/scaling.md) reads the bed as a
# restart does and partitions it with the engine's code and cost model: its 2-part row must be the
# decomposition the 2-rank load case above reports (owned bodies per rank and ghosts per owned body,
# the load case's closing line, after its 2000 steps at rest: a body or two may have moved), every
# stone is owned once, and 1 part has no halo.
"$BUILD/ballast_partition" --checkpoint "$WORK/np2/bed.h5" --parts 2,4 --out "$WORK/partition.md" >"$WORK/partition.log" 2>&1
check partition_study_ran test $? = 0
check partition_study_matches_the_engine "$PY" - "$WORK/partition.md" "$WORK/case.log" <<'PY'
import re, sys
rows = {int(c[0]): c for c in (l.strip("|\n").split("|") for l in open(sys.argv[1]) if re.match(r"\| \d", l))}
stones = int(re.search(r"^(\d+) stones", open(sys.argv[1]).read(), re.M).group(1))
m = re.search(r"decomposition: 2 ranks, (\d+)-(\d+) owned bodies per rank, ([0-9.]+) ghosts", open(sys.argv[2]).read())
owned_max, ghosts_max = float(rows[2][1]), float(rows[2][6].split("/")[0])
print(f"study: {stones} stones; 2 parts: {owned_max:.0f} owned max, {ghosts_max:.3f} ghosts per owned max; engine: {m.group(2)} owned max, {m.group(3)}")
ok = sorted(rows) == [1, 2, 4] and float(rows[1][1]) == stones and float(rows[1][6].split("/")[0]) == 0 and float(rows[1][10]) == 0
ok = ok and abs(owned_max - float(m.group(2))) <= 2 and abs(ghosts_max - float(m.group(3))) <= 0.02
ok = ok and 1.0 < float(rows[2][12].rstrip("x ")) < 2.0 and float(rows[4][1]) < owned_max
sys.exit(0 if ok else 1)
PY
echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
