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
#     --sleeper            the box-test sleeper (spec §7, A28): 0.3 x (box width) x 0.2 m, 46 kg,
#                          centred in x, seated during settling by --seat-force; the stones stay out
#                          of its place and the space above it; --bed-height is then the crib top
#                          (default: the box top) and --depth-under the ballast below the sleeper
#     --depth-under D      ballast below the sleeper [m]    (default 0.3)
#     --sleeper-size SX,SZ bottom width (x) and height of the sleeper; it spans the box's width y
#                          [m] (default 0.3,0.2, the paper's box test)
#     --sleeper-mass M     sleeper mass [kg]                 (default 46)
#     --seat-force F       downward force on the sleeper while settling [N] (default 451 = 46 kg x g)
#     --shake AX,AY,AZ     compaction: amplitude of the box's shaking acceleration [m/s^2]
#                          (default 20,0,20: about 2 g across and 2 g up and down)
#     --shake-frequency NU shaking frequency [Hz]           (default 30)
#     --shake-start T0     start shaking at T0 [s], once the stones have landed (default 0.5)
#     --shake-time T       shake for T seconds; 0 = no shaking (default 0.6: 18 cycles); the bed
#                          then settles to rest unshaken
#     --prep-safety F      time-step safety factor while settling (default 0.4, twice the load cases'
#                          -time_safety; the load cases keep theirs: this one is not written to bed.opts)
#     --checkpoint-every N  write bed.h5 every N steps while settling (default 100000), so a stopped
#                          preparation resumes (below)
#     --porosity-guess P   settled bulk porosity (walls and surface included) the stone count and the
#                          sleeper start height assume with --sleeper
#                          (default 0.5)
#     -- ...               further ballast_dem options (e.g. -contact_kn, -time_safety)
# Writes OUT_DIR/templates/, OUT_DIR/stones.txt (+ insertion report), OUT_DIR/bed.h5 (the prepared
# bed), OUT_DIR/bed.opts (the options a load case restarting from it needs), OUT_DIR/settle.log
# (the engine's log with the "bed at rest" line) and OUT_DIR/bed.txt (a summary). Environment: BUILD (default build), MPIRUN (default mpirun).
# Resumable: run the same command again after a crash, a kill or a wall-clock stop and the settling
# continues from the last bed.h5 (bit for bit the bed an uninterrupted run gives); a folder with
# bed.txt is a finished bed and is kept as it is.
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/prepare_bed.sh OUT_DIR [options]}
shift
box=0.6,0.35,0.5 height= spheres=10 templates=3,1,1 seed=1 np=2 friction=0.5 max_steps=3000000
prep_safety=0.4 checkpoint_every=100000
sleeper=0 depth_under=0.3 sleeper_size=0.3,0.2 sleeper_mass=46 seat_force=451 porosity=0.5 shake=20,0,20 shake_frequency=30 shake_start=0.5 shake_time=0.6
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
    --sleeper) sleeper=1; shift ;;
    --depth-under) depth_under=$2; shift 2 ;;
    --sleeper-size) sleeper_size=$2; shift 2 ;;
    --sleeper-mass) sleeper_mass=$2; shift 2 ;;
    --seat-force) seat_force=$2; shift 2 ;;
    --porosity-guess) porosity=$2; shift 2 ;;
    --prep-safety) prep_safety=$2; shift 2 ;;
    --checkpoint-every) checkpoint_every=$2; shift 2 ;;
    --shake) shake=$2; shift 2 ;;
    --shake-frequency) shake_frequency=$2; shift 2 ;;
    --shake-time) shake_time=$2; shift 2 ;;
    --shake-start) shake_start=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "prepare_bed.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
BUILD=${BUILD:-build}
MPIRUN=${MPIRUN:-mpirun}
export OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1} OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}
export OMPI_MCA_rmaps_base_oversubscribe=${OMPI_MCA_rmaps_base_oversubscribe:-1}
IFS=, read -r nc nl nf <<<"$templates"
if [ -f "$out/bed.txt" ]; then
  echo "prepare_bed.sh: $out holds a prepared bed already ($(grep '^bed at rest' "$out/bed.txt" | cut -c1-60)...); kept"
  exit 0
fi
mkdir -p "$out"
t0=$SECONDS
resume=()
if [ -f "$out/bed.h5" ] && [ -s "$out/stones.txt" ] && [ -s "$out/insertion.fill" ]; then
  resume=(-checkpoint_restart "$(cd "$out" && pwd)/bed.h5")
  echo "prepare_bed.sh: resuming the settling from $out/bed.h5 (step $("${PYTHON:-/usr/bin/python3}" -c "import h5py, sys; print(h5py.File(sys.argv[1], 'r').attrs['step'])" "$out/bed.h5"))"
else
  rm -f "$out/settle.log"
fi
"$BUILD/ballast_templates" --out "$out/templates" --cubic "$nc" --long "$nl" --flat "$nf" --seed "$seed" \
  --spheres "$spheres" >"$out/templates.log"
IFS=, read -r bx by bz <<<"$box"
sleeper_opts=() keep_out=() mass_opts=()
if [ "$sleeper" = 1 ]; then
  height=${height:-$bz}
  # The stones start loose at a solid fraction of about 0.30 (random insertion jams near 0.33) and
  # settle to 1 - porosity: the sleeper starts that much higher than its settled place, and the crib
  # column is as tall as that loose fraction needs. Stones stay out of the sleeper and the chimney
  # above it, so none starts on its top.
  IFS=, read -r sx sz <<<"$sleeper_size"
  read -r mass z0 fill cx <<<"$(python3 - "$bx" "$by" "$bz" "$height" "$depth_under" "$porosity" "$sx" "$sz" <<'PY'
import sys
bx, by, bz, height, under, phi, sx, sz = map(float, sys.argv[1:])
rho, loose = 2650.0, 0.30               # sleeper: width sx (x), height sz, it spans the box width
bed = bx * by * height - sx * by * max(0.0, min(sz, height - under))
mass = rho * (1 - phi) * bed
z0 = under * (1 - phi) / loose          # sleeper bottom at the start
A, Ac = bx * by, sx * by
fill = (mass / rho / loose - Ac * z0) / (A - Ac)
print(f"{mass:.6f} {z0:.6f} {max(fill, z0 + sz):.6f} {bx / 2:.6f}")
PY
)"
  keep_out=(--keep-out "$(python3 -c "print(f'{$cx - $sx / 2},0,$z0,{$cx + $sx / 2},$by,10')")")
  mass_opts=(--mass "$mass")
  sleeper_opts=(-sleeper_enable -sleeper_size "$sx,$by,$sz" -sleeper_center "$cx,$(python3 -c "print($by / 2)"),$(python3 -c "print($z0 + $sz / 2)")"
                -sleeper_mass "$sleeper_mass" -sleeper_free z -sleeper_force "0,0,-$seat_force")
else
  height=${height:-0.3}
  # The loose stones need about 1.6x the settled height; the column may rise above the box top (the
  # engine's domain gets the same margin below).
  fill=$(python3 -c "print(max($bz, 1.8 * $height))")
  mass_opts=(--bed-height "$height")
fi
# Small boxes pack looser when loose (more wall per stone): if the stones find no room, the column
# grows by 20 % and the insertion is tried again (at most three times).
for attempt in 1 2 3 4; do
  [ ${#resume[@]} -gt 0 ] && break  # the stones are in the checkpoint (the column found below is recomputed the same)
  if "$BUILD/ballast_bed" --template-dir "$out/templates" "${mass_opts[@]}" --box-hi "$box" --fill-height "$fill" \
       "${keep_out[@]}" --seed "$seed" --out "$out/stones.txt" --report "$out/insertion.md" >"$out/insertion.log" 2>&1; then
    cat "$out/insertion.log"
    echo "$fill" >"$out/insertion.fill"  # the column a resumed settling needs (the box top follows from it)
    break
  fi
  grep -q "found no place free of overlap" "$out/insertion.log" && [ "$attempt" -lt 4 ] || { cat "$out/insertion.log" >&2; exit 1; }
  old_fill=$fill
  fill=$(python3 -c "print(round(1.2 * $fill, 6))")
  echo "prepare_bed.sh: the loose stones found no room in a $old_fill m column; inserting them into a $fill m column" >&2
done
if [ ${#resume[@]} -gt 0 ]; then
  fill=$(cat "$out/insertion.fill" 2>/dev/null || true)
  [ -n "$fill" ] || { echo "prepare_bed.sh: cannot resume: $out/insertion.fill (the insertion column's height) is missing; remove $out/bed.h5 to start over" >&2; exit 1; }
fi
top=$(python3 -c "print(max($bz, $fill) + 0.01)")
shake_opts=()
if python3 -c "import sys; sys.exit(0 if $shake_time > 0 else 1)"; then
  shake_opts=(-time_shake_acceleration "$shake" -time_shake_frequency "$shake_frequency" -time_shake_from "$shake_start"
              -time_shake_until "$(python3 -c "print($shake_start + $shake_time)")")
fi
kn=5e7 ks=3.3e7
settle=(-contact_friction "$friction" -contact_damping_ratio 0.3 -time_local_damping 0.1 -time_safety "$prep_safety"
        -time_steps "$max_steps" -time_stop_at_rest 1e-6 -time_rest_check_every 500
        -output_series_every 5000 -output_progress_every 50000 -output_snapshots false -checkpoint_at_end true
        -checkpoint_every "$checkpoint_every")
"$MPIRUN" -np "$np" "$BUILD/ballast_dem" -input_stones "$out/stones.txt" -box_lo 0,0,0 -box_hi "$bx,$by,$top" \
  -contact_kn "$kn" -contact_ks "$ks" "${settle[@]}" -output_dir "$out/settle" \
  "${shake_opts[@]}" \
  -checkpoint_file "$out/bed.h5" "${sleeper_opts[@]}" "${extra[@]}" "${resume[@]}" | tee -a "$out/settle.log"
grep -q "^bed at rest" "$out/settle.log" || { echo "prepare_bed.sh: the bed did not come to rest within $max_steps steps" >&2; exit 1; }
# The options a load case restarting from this bed needs (the box and stiffnesses the bed was made
# with, the sleeper's shape; the state itself comes from the checkpoint): scripts/run_case.sh reads it.
# Its -checkpoint_restart line is for direct use; run_case.sh and seat_bed.sh take OUT_DIR/bed.h5
# wherever the folder has moved.
{
  echo "# Written by scripts/prepare_bed.sh: options for a load case restarting from this bed."
  echo "-checkpoint_restart $(cd "$out" && pwd)/bed.h5"
  echo "-box_lo 0,0,0"
  echo "-box_hi $bx,$by,$top"
  echo "-contact_kn $kn"
  echo "-contact_ks $ks"
  # The glue's bed volume (spec §6, A20) from the measured surface (mean of the column tops), not
  # from the highest stone top, which sticks out of the rough surface by up to a stone.
  echo "-glue_bed_top $(sed -n 's/^bed at rest.*surface at z = \([0-9.e+-]*\) m.*/\1/p' "$out/settle.log")"
  if [ "$sleeper" = 1 ]; then
    echo "-sleeper_enable"
    echo "-sleeper_size $sx,$by,$sz"
    echo "-sleeper_mass $sleeper_mass"
    echo "-sleeper_free z"
  fi
  if [ ${#extra[@]} -gt 0 ]; then echo "# the further options it was prepared with (later ones win)"; echo "${extra[*]}"; fi
} >"$out/bed.opts"
{
  echo "prepared bed: $out/bed.h5 (load cases: -options_file $out/bed.opts)"
  echo "shaken at $shake m/s^2, $shake_frequency Hz, for $shake_time s from t = $shake_start s"
  echo "settled at time-step safety $prep_safety"
  echo "box $box m, target height $height m$([ "$sleeper" = 1 ] && echo ", sleeper with $depth_under m below it, seated by $seat_force N"), $spheres pebbles per stone, templates $templates, seed $seed, $np ranks, friction $friction"
  grep "^ballast_bed:" "$out/insertion.log" || true
  grep "^bed at rest" "$out/settle.log"
  grep "^sleeper bottom" "$out/settle.log" || true
  echo "wall time $((SECONDS - t0)) s"
} | tee "$out/bed.txt"
