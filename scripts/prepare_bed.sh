#!/usr/bin/env bash
# Bed preparation (issue 4, docs/stones.md): stone templates -> random non-overlapping insertion ->
# settling under gravity until the bed is at rest (E_kin < 1e-6 of its potential energy) -> the
# prepared-bed checkpoint a load case restarts from, with the bed's surface and porosity.
#
#   scripts/prepare_bed.sh OUT_DIR [options]
#     --box X,Y,Z          box interior [m]                 (default 0.6,0.35,0.5, the paper's box)
#     --bed-height H       target settled bed height [m]    (default 0.3: 300 mm of ballast under the sleeper)
#     --spheres N          pebbles per stone (resolution)   (default 10)
#     --templates C,L,F    templates per class              (default 3,1,1)
#     --seed S             templates and insertion          (default 1)
#     --np P               MPI ranks                        (default 2)
#     --prep-friction MU   friction while settling          (default 0.5 = Table 2; lower packs denser)
#     --max-steps N        give up after N steps            (default 3000000)
#     -- ...               further ballast_dem options (e.g. -contact_kn, -time_safety)
# Writes OUT_DIR/templates/, OUT_DIR/stones.txt (+ insertion report), OUT_DIR/bed.h5 (the prepared
# bed), OUT_DIR/settle.log (the engine's log with the "bed at rest" line) and OUT_DIR/bed.txt (a
# summary). Environment: BUILD (default build), MPIRUN (default mpirun).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/prepare_bed.sh OUT_DIR [options]}
shift
box=0.6,0.35,0.5 height=0.3 spheres=10 templates=3,1,1 seed=1 np=2 friction=0.5 max_steps=3000000
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --box) box=$2; shift 2 ;;
    --bed-height) height=$2; shift 2 ;;
    --spheres) spheres=$2; shift 2 ;;
    --templates) templates=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --np) np=$2; shift 2 ;;
    --prep-friction) friction=$2; shift 2 ;;
    --max-steps) max_steps=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "prepare_bed.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
BUILD=${BUILD:-build}
MPIRUN=${MPIRUN:-mpirun}
export OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1} OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}
export OMPI_MCA_rmaps_base_oversubscribe=${OMPI_MCA_rmaps_base_oversubscribe:-1}
IFS=, read -r nc nl nf <<<"$templates"
mkdir -p "$out"
t0=$SECONDS
"$BUILD/ballast_templates" --out "$out/templates" --cubic "$nc" --long "$nl" --flat "$nf" --seed "$seed" \
  --spheres "$spheres" >"$out/templates.log"
# The loose stones need about 1.6x the settled height; the column may rise above the box top (the
# engine's domain gets the same margin below).
IFS=, read -r bx by bz <<<"$box"
fill=$(python3 -c "print(max($bz, 1.8 * $height))")
"$BUILD/ballast_bed" --template-dir "$out/templates" --bed-height "$height" --box-hi "$box" --fill-height "$fill" \
  --seed "$seed" --out "$out/stones.txt" --report "$out/insertion.md" | tee "$out/insertion.log"
top=$(python3 -c "print(max($bz, $fill) + 0.01)")
"$MPIRUN" -np "$np" "$BUILD/ballast_dem" -input_stones "$out/stones.txt" -box_lo 0,0,0 -box_hi "$bx,$by,$top" \
  -contact_kn 5e7 -contact_ks 3.3e7 -contact_friction "$friction" -contact_damping_ratio 0.3 -time_local_damping 0.1 \
  -time_steps "$max_steps" -time_stop_at_rest 1e-6 -time_rest_check_every 500 -output_dir "$out/settle" \
  -output_series_every 5000 -output_progress_every 50000 -output_snapshots false \
  -checkpoint_at_end true -checkpoint_file "$out/bed.h5" "${extra[@]}" | tee "$out/settle.log"
grep -q "^bed at rest" "$out/settle.log" || { echo "prepare_bed.sh: the bed did not come to rest within $max_steps steps" >&2; exit 1; }
{
  echo "prepared bed: $out/bed.h5"
  echo "box $box m, target height $height m, $spheres pebbles per stone, templates $templates, seed $seed, $np ranks, friction $friction"
  grep "^ballast_bed:" "$out/insertion.log" || true
  grep "^bed at rest" "$out/settle.log"
  echo "wall time $((SECONDS - t0)) s"
} | tee "$out/bed.txt"
