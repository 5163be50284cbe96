#!/bin/bash
# A full-track-length model (issue 18): 100 sleepers, periodic, ~1 M spheres, on 2 ranks.
set -u
B=/work/runs/bin_ghost
OUT=/work/runs/track100
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
cd $OUT
[ -f scene/track.opts ] || /usr/bin/time -v $B/ballast_track --out scene --sleepers 100 --periodic > generate.log 2>&1
cd scene
# Compaction: 10 g, local damping 0.5, sleepers seated by 4 kN, 3000 steps (not at rest).
[ -f prep/checkpoint.h5 ] || /usr/bin/time -v mpirun -np 2 $B/ballast_dem -options_file track.opts -track_sleeper_force 0,0,-4000 \
  -time_gravity 0,0,-98.1 -time_local_damping 0.5 -contact_damping_ratio 0.3 -time_steps 3000 \
  -bond_model revised -glue_amount 48 -bond_create never -output_dir prep -output_snapshots false -output_series_every 500 \
  -log_view > ../prep.log 2>&1
# Loaded and glued at the restart: travelling train load, 2000 steps, one snapshot at the end with
# the per-contact energy fields.
/usr/bin/time -v mpirun -np 2 $B/ballast_dem -options_file track.opts -checkpoint_restart prep/checkpoint.h5 \
  -train_load -train_ramp 0.01 -track_sleeper_force 0,0,0 -bond_model revised -glue_amount 48 -bond_modulus 39e6 \
  -bond_create start -contact_damping_ratio 0.15 -time_steps 5000 -output_dir load -output_snapshot_every 0 \
  -output_contact_fields all -output_series_every 500 -checkpoint_at_end false -log_view > ../load.log 2>&1
echo "rc=$?" >> ../load.log
