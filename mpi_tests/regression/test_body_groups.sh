#!/usr/bin/env bash
# Fixed, moved and loaded bodies through the binary's options (issue 20 item 5; -fix_*, -move_*,
# -load_*):
#  1. spec T5, the cantilever chain: N = 5 glue bonds between 6 spheres (R = 10 mm, 0.2 mm apart:
#     BB-N bonds, no contact), sphere 1 fixed (-fix_ids 1), a transverse tip force on sphere 6
#     (-load_ids 6 -load_force), relaxed by local damping: the tip deflection is the exact discrete
#     (F/k_th) sum a_i^2 + N F/K_s to 1e-4 (k_th = kbar_n I, K_s = kbar_s A of the bond in the
#     snapshot), the root has not moved by one bit, the same final state on 1 and 2 ranks, and the
#     energy budget closes (the load's work is body work);
#  2. the same chain as a restart chain: 1 run = 2 runs (bitwise final dump);
#  3. a moved body: a sphere pushed at -move_velocity into a resting one keeps its velocity to the
#     bit, the other is pushed ahead; the constraint's work enters the budget (residual small);
#  4. a -load_table force ramp on a free sphere gives the displacement of the integrated table;
#  5. bad groups are refused at set-up, naming the option and the value.
#
#   bash test_body_groups.sh <path/to/ballast_dem> [work_dir]
set -u
. "$(dirname "$0")/common.sh"
HERE=$(cd "$(dirname "$0")" && pwd)
PY=${DEM_H5PY_PYTHON:-/usr/bin/python3}
cd "$WORK" && rm -rf chain* push* table* bad*.log ./*.txt

R=0.01 G=0.0002 N=5 F=0.0001
awk -v R=$R -v G=$G -v N=$N 'BEGIN { for (k = 0; k <= N; ++k) printf "%d %.6f 0.05 0.05 %.4f\n", k + 1, 0.02 + k * (2 * R + G), R }' >chain.txt
CHAIN=(-input_file chain.txt -box_lo 0,0,0 -box_hi 0.16,0.1,0.1 -box_walls false -time_gravity 0,0,0
       -bond_model revised -glue_critical_size 0.001 -bond_create start -contact_damping_ratio 0
       -fix_ids 1 -load_ids $((N + 1)) -load_force 0,0,-$F -time_local_damping 0.7
       -output_snapshot_every 0 -output_series_every 5000 -checkpoint_at_end false)
timeout 300 "$MPIRUN" -np 1 "$BIN" "${CHAIN[@]}" -time_steps 400000 -output_dir chain1 -output_final_dump chain1/final.txt >chain1.log 2>&1
check chain_np1_runs test $? = 0
check chain_reports_its_groups grep -q "run: bodies fixed 1, moved 0, loaded 1" chain1.log
timeout 300 "$MPIRUN" -np 2 "$BIN" "${CHAIN[@]}" -time_steps 400000 -output_dir chain2 -output_final_dump chain2/final.txt >chain2.log 2>&1
check chain_np2_runs test $? = 0
check chain_same_on_1_and_2_ranks cmp -s chain1/final.txt chain2/final.txt
# The restart chain: 200,000 steps, a checkpoint, 200,000 more.
timeout 300 "$MPIRUN" -np 2 "$BIN" "${CHAIN[@]}" -time_steps 200000 -output_dir chainA -checkpoint_at_end true >chainA.log 2>&1
timeout 300 "$MPIRUN" -np 1 "$BIN" "${CHAIN[@]}" -time_steps 400000 -output_dir chainA -checkpoint_restart chainA/checkpoint.h5 \
  -output_final_dump chainA/final.txt >chainB.log 2>&1
check chain_restart_runs test $? = 0
check chain_restart_same_as_one_run cmp -s chain1/final.txt chainA/final.txt

PYTHONPATH="$HERE" "$PY" - "$WORK" $R $G $N $F <<'PYEOF'
import glob, math, sys
import h5py, numpy as np
from final_dump import Checks, read_dump as dump
work, R, G, N, F = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
check = Checks()
snap = sorted(glob.glob(f"{work}/chain1/snap_*.h5"))[-1]
with h5py.File(snap, "r") as f:
    b = f["bonds"]
    area, rbar = b["area"][...].ravel(), b["radius"][...].ravel()
    kn, ks = b["normal_stiffness"][...].ravel(), b["shear_stiffness"][...].ravel()
    types = b["type"][...].ravel()
check("five_bbn_bonds", len(area) == N and (types == 1).all(), f"{len(area)} bonds of types {set(types.tolist())}")
# Every bond alike (equal spheres, equal gaps): k_th = kbar_n I with I = pi rbar^4 / 4, K_s = kbar_s A.
I = math.pi * rbar[0] ** 4 / 4
kth, Ks = kn[0] * I, ks[0] * area[0]
s = 2 * R + G  # centre spacing; bond i (1-based from the root) sits (2N - 2i + 1) s / 2 from the tip
sum_a2 = sum(((2 * N - 2 * i + 1) * s / 2) ** 2 for i in range(1, N + 1))
want = F / kth * sum_a2 + N * F / Ks
rows = dump(f"{work}/chain1/final.txt")
start = {int(l.split()[0]): [float(v) for v in l.split()[1:]] for l in open(f"{work}/chain.txt")}
tip = start[N + 1][2] - rows[N + 1]["z"]
print(f"tip deflection {tip:.9e} m, exact discrete {want:.9e} m (bending {F / kth * sum_a2:.4e}, shear {N * F / Ks:.4e}), "
      f"relative error {abs(tip - want) / want:.2e}")
check("cantilever_tip_deflection_T5", abs(tip - want) <= 1e-4 * want, f"{tip} vs {want}")
check("deflection_small_against_R", want < 1e-3 * R, f"{want}")
root = [rows[1][c] for c in ("x", "y", "z")]
check("root_did_not_move", root == start[1][:3], f"{root} vs {start[1][:3]}")
ser = np.genfromtxt(f"{work}/chain1/series.csv", delimiter=",", names=True)
check("load_work_booked", ser["body_work"][-1] > 0 and abs(ser["body_work"][-1] - F * tip) < 0.05 * F * tip,
      f"body_work {ser['body_work'][-1]} vs F tip {F * tip}")
res = np.abs(ser["residual"][-1]) if "residual" in ser.dtype.names else np.nan
check("budget_closes", res < 1e-3, f"residual {res}")
sys.exit(0 if check.ok else 1)
PYEOF
check chain_closed_forms test $? = 0

# 1b. The same groups by tag (the particle file's 6th column: root 7, tip 9, the rest 0): the same
# bits as by id, on 2 ranks and through a restart on 1; the tags are in the checkpoint and the
# snapshots.
awk '{ printf "%s %s\n", $0, NR == 1 ? 7 : NR == 6 ? 9 : 0 }' chain.txt >chain_tagged.txt
TAGGED=()
for ((k = 0; k < ${#CHAIN[@]}; ++k)); do
  case "${CHAIN[k]}" in
    chain.txt) TAGGED+=(chain_tagged.txt) ;;
    -fix_ids) TAGGED+=(-fix_tags 7); k=$((k + 1)) ;;
    -load_ids) TAGGED+=(-load_tags 9); k=$((k + 1)) ;;
    *) TAGGED+=("${CHAIN[k]}") ;;
  esac
done
timeout 300 "$MPIRUN" -np 2 "$BIN" "${TAGGED[@]}" -time_steps 400000 -output_dir tags2 -output_final_dump tags2/final.txt >tags2.log 2>&1
check tags_np2_runs test $? = 0
check tags_report_the_groups grep -q "run: bodies fixed 1, moved 0, loaded 1" tags2.log
check tags_same_bits_as_ids cmp -s chain1/final.txt tags2/final.txt
timeout 300 "$MPIRUN" -np 2 "$BIN" "${TAGGED[@]}" -time_steps 200000 -output_dir tagsA -checkpoint_at_end true >tagsA.log 2>&1
timeout 300 "$MPIRUN" -np 1 "$BIN" "${TAGGED[@]}" -time_steps 400000 -output_dir tagsA -checkpoint_restart tagsA/checkpoint.h5 \
  -output_final_dump tagsA/final.txt >tagsB.log 2>&1
check tags_restart_runs test $? = 0
check tags_restart_same_as_one_run cmp -s chain1/final.txt tagsA/final.txt
"$PY" - tagsA/checkpoint.h5 "$(ls tags2/snap_*.h5 | tail -1)" <<'PYEOF'
import sys, h5py, numpy as np
want = {1: 7, 6: 9, 2: 0, 3: 0, 4: 0, 5: 0}
ok = True
for path, ids in ((sys.argv[1], "gid"), (sys.argv[2], "id")):
    with h5py.File(path, "r") as f:
        got = dict(zip(f["bodies"][ids][...].ravel().tolist(), f["bodies"]["tag"][...].ravel().tolist()))
    print(("PASS" if got == want else "FAIL") + f" tags_in_{path.split('/')[-1]}: {got}")
    ok &= got == want
sys.exit(0 if ok else 1)
PYEOF
check tags_kept_in_files test $? = 0

# 3. A moved sphere pushes a resting one along x (no gravity, no walls).
printf '%s\n' "1 0.03 0.05 0.05 0.01" "2 0.0505 0.05 0.05 0.01" >push.txt
PUSH=(-input_file push.txt -box_lo 0,0,0 -box_hi 0.2,0.1,0.1 -box_walls false -time_gravity 0,0,0 -contact_damping_ratio 0.2
      -move_ids 1 -move_velocity 0.05,0,0 -time_steps 20000 -output_series_every 1000 -output_snapshot_every 0 -checkpoint_at_end false)
timeout 300 "$MPIRUN" -np 2 "$BIN" "${PUSH[@]}" -output_dir push -output_final_dump push/final.txt >push.log 2>&1
check push_runs test $? = 0
PYTHONPATH="$HERE" "$PY" - "$WORK" <<'PYEOF'
import sys
import numpy as np
from final_dump import Checks, read_dump as dump
work = sys.argv[1]
rows = dump(f"{work}/push/final.txt")
ser = np.genfromtxt(f"{work}/push/series.csv", delimiter=",", names=True)
t = ser["time"][-1]
check = Checks()
v1 = [rows[1][c] for c in ("vx", "vy", "vz")]
check("moved_body_keeps_its_velocity", v1 == [0.05, 0.0, 0.0], str(v1))
check("moved_body_where_it_was_sent", abs(rows[1]["x"] - (0.03 + 0.05 * t)) < 1e-9, f"{rows[1]['x']} vs {0.03 + 0.05 * t}")
# It touches the other after 0.5 mm / 0.05 m/s = 0.01 s; from then on it pushes it ahead.
check("the_other_is_pushed_ahead", t > 0.012 and rows[2]["x"] > 0.0505 + 0.5 * 0.05 * (t - 0.01) and rows[2]["vx"] > 0.0,
      f"t {t}, {rows[2]}")
check("constraint_work_booked", ser["boundary_work"][-1] > 0, f"boundary_work {ser['boundary_work'][-1]}")
res = abs(ser["residual"][-1])
check("budget_closes_with_a_moved_body", res < 1e-3, f"residual {res}")
sys.exit(0 if check.ok else 1)
PYEOF
check push_closed_forms test $? = 0

# 4. A force table: F_x = 0 at t = 0 rising to 0.01 N at t = 0.1 s on a free sphere (m = rho 4/3 pi r^3).
printf '%s\n' "# t fx fy fz" "0 0 0 0" "0.1 0.01 0 0" >ramp.txt
printf '%s\n' "1 0.05 0.05 0.05 0.01" >table.txt
timeout 300 "$MPIRUN" -np 1 "$BIN" -input_file table.txt -box_lo 0,0,0 -box_hi 0.2,0.1,0.1 -box_walls false -time_gravity 0,0,0 \
  -load_ids 1 -load_table ramp.txt -time_dt 1e-5 -time_steps 10000 -output_series_every 1000 -output_snapshot_every 0 \
  -checkpoint_at_end false -output_dir table -output_final_dump table/final.txt >table.log 2>&1
check table_runs test $? = 0
PYTHONPATH="$HERE" "$PY" - "$WORK" <<'PYEOF'
import math, sys
from final_dump import read_dump as dump
work = sys.argv[1]
rows = dump(f"{work}/table/final.txt")
m = 2650 * 4 / 3 * math.pi * 0.01 ** 3
t = 0.1
want = 0.01 / 0.1 / m * t ** 3 / 6  # x = a' t^3 / 6 under F = (0.01 N / 0.1 s) t
got = rows[1]["x"] - 0.05
print(f"table ramp: displacement {got:.6e} m, closed form {want:.6e} m")
sys.exit(0 if abs(got - want) < 1e-3 * want else 1)
PYEOF
check load_table_ramp_displacement test $? = 0

# 5. Refused at set-up, naming the option and the value.
expect_refused() {  # expect_refused <name> <pattern> <options...>
  local name=$1 pattern=$2
  shift 2
  timeout 60 "$MPIRUN" -np 1 "$BIN" -input_file chain.txt -box_lo 0,0,0 -box_hi 0.16,0.1,0.1 -time_steps 10 -output_dir "bad_$name" \
    "$@" >"bad_$name.log" 2>&1
  local rc=$?
  check "refused_$name" test "$rc" = 1
  check "message_$name" grep -q -- "$pattern" "bad_$name.log"
  check "nothing_written_$name" test ! -e "bad_$name/series.csv"
}
expect_refused ids_range "Option -fix_ids 3-1: '3-1' is not a body id" -fix_ids 3-1
expect_refused tags_without_tag_column "Option -fix_tags: the bodies have no tags" -fix_tags 7
expect_refused tag_negative "Option -load_tags -2: '-2' is not a tag" -load_tags -2 -load_force 1,0,0
expect_refused ids_text "Option -load_ids 2,x: 'x' is not a body id" -load_ids 2,x -load_force 1,0,0
expect_refused force_without_group "Option -load_force/-load_torque/-load_table given without -load_ids" -load_force 1,0,0
expect_refused region_order "Option -move_region: hi must exceed lo" -move_region 0.1,0,0,0.05,1,1 -move_velocity 1,0,0
expect_refused table_missing "Option -load_table 'nowhere.txt': cannot read" -load_ids 1 -load_table nowhere.txt
printf '%s\n' "0 0 0 0" "0 1 0 0" >bad_table.txt
expect_refused table_order "does not follow" -load_ids 1 -load_table bad_table.txt
echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
