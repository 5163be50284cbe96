#!/usr/bin/env bash
# ParaView sees the scene as it is (issue 20 item 3; docs/output.md, "ParaView"): a glued bed of
# 32 two-pebble stones under a sleeper, on 2 ranks, restarted once; ParaView's XDMF reader (pvpython)
# must find every snapshot of both runs, the stones as their 64 pebbles, the box walls and the
# sleeper as 32 points / 24 triangles, one line cell per contact and per bond carrying the fields
# of the HDF5 file, the lines joining the pebbles they belong to; and postproc/render_scene.py
# must draw a picture of it under xvfb-run.
#
#   bash test_paraview.sh <path/to/ballast_dem> [work_dir]
# Needs pvpython and xvfb-run (Debian: paraview python3-paraview xvfb; scripts/quickstart.sh test
# installs them); without them it exits 77, which ctest reports as skipped.
set -u
. "$(dirname "$0")/common.sh"
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
for tool in pvpython xvfb-run; do
  command -v $tool >/dev/null || { echo "SKIP: $tool not found (apt-get install paraview python3-paraview xvfb)"; exit 77; }
done
cd "$WORK" && rm -rf run ./*.log stones.txt pair.tmpl picture.png

# 4 x 4 x 2 stones of two pebbles (r = 14 mm, 20 mm apart) touching in z, the sleeper 0.2 mm
# above them; gravity settles the bed, glue bonds it at step 3000 (D = 1 mm).
cp "$HERE/data/pair.tmpl" pair.tmpl
{
  printf '%s\n' 'ballastdem-stones 1' 'template pair.tmpl' 'density 2650' 'stones 32'
  k=0
  for iz in 0 1; do for iy in 0 1 2 3; do for ix in 0 1 2 3; do
    k=$((k + 1))
    awk -v k=$k -v ix=$ix -v iy=$iy -v iz=$iz 'BEGIN { printf "%d 0 0.03 %.4f %.4f %.4f 1 0 0 0\n", k, 0.03 + 0.06 * ix, 0.02 + 0.04 * iy, 0.0145 + 0.028 * iz }'
  done; done; done
} >stones.txt
SCENE=(-input_stones stones.txt -box_lo 0,0,0 -box_hi 0.24,0.16,0.12 -time_gravity 0,0,-9.81
       -sleeper_enable -sleeper_center 0.12,0.08,0.0667 -sleeper_size 0.16,0.12,0.02 -sleeper_mass 2 -sleeper_free z
       -contact_damping_ratio 0.3 -bond_model revised -glue_critical_size 0.001 -bond_create step -bond_create_step 3000
       -output_snapshot_every 2000 -output_dir run -checkpoint_file run/checkpoint.h5)
timeout 300 "$MPIRUN" -np 2 "$BIN" "${SCENE[@]}" -time_steps 6000 >first.log 2>&1
check first_run_exits_0 test $? = 0
timeout 300 "$MPIRUN" -np 2 "$BIN" "${SCENE[@]}" -time_steps 12000 -checkpoint_restart run/checkpoint.h5 >restart.log 2>&1
check restart_exits_0 test $? = 0
check index_keeps_the_first_runs_snapshots grep -q '^2000 ' run/snapshots.index
check index_has_the_restarts_snapshots grep -q '^12000 ' run/snapshots.index
# Stones' files describe themselves (issue 20 item 4): pebbles, shapes, bonds, sleeper faces.
/usr/bin/python3 "$HERE/h5_described.py" run/*.h5
check every_group_described_every_dataset_with_units test $? = 0

pvpython "$HERE/paraview_check.py" "$WORK/run" 32 2 0.014 32 24 2>pvpython.err | tee paraview.log
check paraview_reader_checks test "${PIPESTATUS[0]}" = 0
grep -q "^PASS step_12000_bonds_one_line_each" paraview.log
check the_last_snapshot_has_bonds test $? = 0
grep -q "^PASS step_12000_contacts_one_line_each" paraview.log
check the_last_snapshot_has_contacts test $? = 0

# The picture: pebbles coloured by speed, contacts by force, walls; not blank.
timeout 300 xvfb-run -a pvpython "$ROOT/postproc/render_scene.py" run/snapshots.xmf picture.png --size 800,500 >render.log 2>&1
check render_exits_0 test $? = 0
/usr/bin/python3 - picture.png <<'PYEOF'
import sys
import matplotlib.image as mpimg
import numpy as np
img = mpimg.imread(sys.argv[1])[..., :3]
coloured = (np.abs(img - img[0, 0]).sum(axis=2) > 0.1).mean()
print(f"picture {img.shape[1]}x{img.shape[0]}, {100 * coloured:.1f} % of the pixels differ from the background")
sys.exit(0 if img.shape[:2] == (500, 800) and coloured > 0.02 else 1)
PYEOF
check picture_is_not_blank test $? = 0
echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
