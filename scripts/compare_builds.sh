#!/usr/bin/env bash
# Do two builds give the same bits? The acceptance check of a re-housing (issue 17): the same short
# runs with both binaries, on 1 and 2 ranks, then `cmp` of every final dump and series.csv and the
# field-by-field compare of the checkpoints (mpi_tests/regression/checkpoint_tool.py); with BED, the
# demo box's snapshots group by group, whatever their rows' order (checkpoint_tool.py compare-snapshot).
#
#   scripts/compare_builds.sh BASE_BUILD NEW_BUILD [OUT]      (OUT default /tmp/compare_builds)
#   BED=<prepared bed folder>  adds the README demo's glued box case (scripts/run_case.sh glue48
#                              from that bed, past the cycles' start, so the bed is bonded)
# Scenes: S1 and S2 (../shared/bench), S2 glued at 48 kg/m^3, a restart chain of glued S2
# (checkpoint at half way, restart to the end), a 4-sleeper track section (ballast_track), and the
# demo box with BED. Prints one SAME/DIFF line per compared file; exits 1 on any DIFF.
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
base=$(readlink -f "${1:?usage: compare_builds.sh BASE_BUILD NEW_BUILD [OUT]}")
new=$(readlink -f "${2:?usage: compare_builds.sh BASE_BUILD NEW_BUILD [OUT]}")
out=${3:-/tmp/compare_builds}
rm -rf "$out"
mkdir -p "$out"
out=$(readlink -f "$out")
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
PY=${DEM_H5PY_PYTHON:-/usr/bin/python3}
tool=$root/mpi_tests/regression/checkpoint_tool.py
GLUE=(-bond_model revised -glue_amount 48 -bond_modulus 39e6 -glue_density 1100)
failed=0

# run WHO NP NAME [options...]: one run of build WHO (base|new) into $out/WHO/NAME_npNP
run() {
  local who=$1 np=$2 name=$3
  shift 3
  local bin=$base/ballast_dem
  [ "$who" = new ] && bin=$new/ballast_dem
  local dir=$out/$who/${name}_np$np
  mkdir -p "$dir"
  if ! mpirun -np "$np" --oversubscribe "$bin" "$@" -output_dir "$dir" -output_final_dump "$dir/final_dump.txt" \
      -checkpoint_file "$dir/checkpoint.h5" > "$dir/log.txt" 2>&1; then
    echo "FAIL run $who $name np$np (see $dir/log.txt)"
    failed=1
  fi
}

# same NAME_npNP FILE: compare one output file of the two builds
same() {
  local a=$out/base/$1/$2 b=$out/new/$1/$2
  local ok=1
  case "$2" in
    # A sphere scene no longer stores the clump fields (BodyStore::clump_fields).
    # A snapshot: every group's datasets bit for bit, whatever the rows' order (each rank writes its
    # rows, so the order follows the partition, which a build may change without changing the
    # trajectory); the root's attributes (provenance: the run's folder, date, code version) left out.
    snap_*.h5) "$PY" "$tool" compare-snapshot "$a" "$b" > "$out/cmp_$1_$2.txt" 2>&1 || ok=0 ;;
    *.h5) "$PY" "$tool" compare "$a" "$b" --dropped shape,scale,angular_momentum,orientation_reference \
            > "$out/cmp_$1_$2.txt" 2>&1 || ok=0 ;;
    *) cmp -s "$a" "$b" || ok=0 ;;
  esac
  if [ "$ok" = 1 ]; then echo "SAME $1/$2"; else echo "DIFF $1/$2"; failed=1; fi
}

both() {  # both NP NAME [options...]
  local np=$1 name=$2
  shift 2
  run base "$np" "$name" "$@"
  run new "$np" "$name" "$@"
}

for np in 1 2; do
  both "$np" s1 -options_file inputs/bench/s1_settle.opts -time_steps 2000 -output_series_every 250
  both "$np" s2 -options_file inputs/bench/s2_dense.opts -time_steps 300 -output_series_every 50
  both "$np" s2_glued -options_file inputs/bench/s2_dense.opts "${GLUE[@]}" -time_steps 300 -output_series_every 50 \
    -checkpoint_at_end true
  # Restart chain: 150 steps with a checkpoint, then a restart to 300.
  both "$np" chain -options_file inputs/bench/s2_dense.opts "${GLUE[@]}" -time_steps 150 -output_series_every 50 \
    -checkpoint_at_end true
  for who in base new; do
    d=$out/$who/chain_np$np
    cp "$d/checkpoint.h5" "$d/half.h5"
    run "$who" "$np" chain -options_file inputs/bench/s2_dense.opts "${GLUE[@]}" -time_steps 300 -output_series_every 50 \
      -checkpoint_at_end true -checkpoint_restart "$d/half.h5"
  done
  for f in final_dump.txt series.csv; do
    same "s1_np$np" $f
    same "s2_np$np" $f
    same "s2_glued_np$np" $f
    same "chain_np$np" $f
  done
  same "s2_glued_np$np" checkpoint.h5
  same "chain_np$np" checkpoint.h5
done

# A track section: 4 sleepers on a bed of spheres with shoulders and slopes (docs/track.md).
"$base/ballast_track" --out "$out/track_scene" --sleepers 4 --spacing 0.5 --sleeper-size 0.2,0.8,0.08 --depth-under 0.1 \
  --shoulder 0.15 --slope 1.5 --radius 18mm,22mm --seed 7 > "$out/track_scene.log" 2>&1
for np in 1 2; do
  for who in base new; do
    ( cd "$out/track_scene" && run "$who" "$np" track -options_file track.opts -track_sleeper_mass 2 -track_sleeper_force 0,0,-400 \
        -time_gravity 0,0,-200 -contact_damping_ratio 0.5 -time_local_damping 0.7 -time_steps 600 -output_series_every 100 \
        -output_snapshots false -checkpoint_at_end true )
  done
  same "track_np$np" final_dump.txt
  same "track_np$np" series.csv
  same "track_np$np" checkpoint.h5
done

# The README demo's glued box case from a prepared bed, past the cycles' start (bonding).
if [ -n "${BED:-}" ]; then
  # -time_steps counts from step 0: the bed's own steps first. A short ramp and hold (3000 steps)
  # put the bonding (about 6000 steps after the bed) and 3000 bonded steps inside the run.
  bed_step=$("$PY" "$tool" step "$BED/bed.h5") || { echo "compare_builds.sh: cannot read the step of $BED/bed.h5" >&2; exit 2; }
  for np in 1 2; do
    both "$np" demo -options_file "$BED/bed.opts" -options_file inputs/box/load_case.opts -options_file inputs/box/glue48.opts \
      -train_cycles 2 -train_axle_load 41692.5 -train_fconst 1000 -train_ramp 0.002 -train_hold 0.003 \
      -time_steps "$((bed_step + ${DEMO_STEPS:-9000}))" -output_series_every 500 -output_snapshots true -output_snapshot_every 3000 \
      -checkpoint_at_end true
    same "demo_np$np" final_dump.txt
    same "demo_np$np" series.csv
    same "demo_np$np" checkpoint.h5
    for f in "$out/base/demo_np$np"/snap_*.h5; do [ -e "$f" ] && same "demo_np$np" "$(basename "$f")"; done
  done
fi
[ "$failed" = 0 ] && echo "ALL SAME" || echo "SOME DIFFER"
exit "$failed"
