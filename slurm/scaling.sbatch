#!/bin/bash
# One run of a strong or weak scaling study (submitted once per rank count by slurm/scaling_submit.sh),
# or the report of a finished study.
#   sbatch --ntasks=P [--exclusive] slurm/scaling.sbatch <strong|weak> <out_dir> <nx,ny,nz> <steps> [options_file|-] [ballast_dem options...]
#   bash slurm/scaling.sbatch ...                    # without Slurm: mpirun -np $BALLAST_NP
#   bash slurm/scaling.sbatch --report <out_dir>     # efficiency table of the runs in out_dir
# Scene: spheres generated on a lattice (-input_generate lattice) settle under gravity in a box
# that fits the lattice (spacing 10.1 mm, radii 3.5-5 mm, the settle scene of the regression tests).
#   strong: the lattice is nx,ny,nz on every rank count (fixed problem size);
#   weak:   the lattice is (nx*P),ny,nz on P ranks (fixed size per rank; the box grows along x).
# The options file (optional) comes after the built-in physics and may change it (contact law,
# time step, ...), but it must not set -input_file (which wins over the lattice); the lattice, box,
# -time_steps and output options are set after it, and the extra options come last (they win).
# Each run writes <out_dir>/<mode>_np<P>/ and <out_dir>/<mode>_np<P>.log and appends
#   mode,ranks,bodies,steps,seconds,mparticle_steps_per_s,job
# to <out_dir>/results.csv (seconds = time loop, from the "done:" line). --report writes
# <out_dir>/scaling.md: strong efficiency T(P0)·P0/(T(P)·P), weak efficiency T(P0)/T(P), with
# P0 the smallest rank count of each mode.
# Site placeholders: delete one "#" and fill in (or give them to sbatch); the time limit
# should leave room for BALLAST_MARGIN (docs/slurm.md). Module loads: slurm/site.sh.example.
##SBATCH --account=<project>
##SBATCH --partition=<partition>
##SBATCH --time=04:00:00
#SBATCH --job-name=ballast-scaling
#SBATCH --output=ballastdem-scaling-%j.out
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -uo pipefail
# Find slurm/lib.sh (sbatch runs a copy of this script from slurmd's spool folder).
_d=${BALLAST_ROOT:+$BALLAST_ROOT/slurm}
[[ -n $_d && -f $_d/lib.sh ]] || _d=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if [[ ! -f $_d/lib.sh && -n ${SLURM_JOB_ID:-} ]]; then
  _d=$(dirname "$(scontrol show job "$SLURM_JOB_ID" 2>/dev/null | sed -n 's/^ *Command=\([^ ]*\).*/\1/p' | head -n 1)")
fi
[[ -f $_d/lib.sh ]] || _d=${SLURM_SUBMIT_DIR:-.}/slurm
# shellcheck source=lib.sh
. "$_d/lib.sh" || { echo "ERROR: slurm/lib.sh not found; set BALLAST_ROOT to the repository" >&2; exit 2; }

report() {
  local csv=$1/results.csv md=$1/scaling.md
  [[ -s $csv ]] || die "no results in $csv"
  # The last line of each (mode, ranks) counts (a rerun replaces an earlier one).
  awk -F, '
    $1 != "mode" { key = $1 SUBSEP $2; row[key] = $0; if (!(key in seen)) { seen[key] = 1; order[++n] = key } }
    END {
      print "| mode | ranks | bodies | steps | time loop [s] | Mparticle-steps/s | efficiency |"
      print "|---|---|---|---|---|---|---|"
      for (m = 1; m <= 2; m++) {
        mode = (m == 1 ? "strong" : "weak"); p0 = 0
        for (i = 1; i <= n; i++) { split(row[order[i]], f, ","); if (f[1] == mode && (p0 == 0 || f[2] + 0 < p0)) { p0 = f[2] + 0; t0 = f[5] + 0 } }
        if (p0 == 0) continue
        # rows of this mode, sorted by rank count
        delete r; delete pr; cnt = 0
        for (i = 1; i <= n; i++) { split(row[order[i]], f, ","); if (f[1] == mode) { cnt++; r[cnt] = row[order[i]]; pr[cnt] = f[2] + 0 } }
        for (a = 1; a <= cnt; a++) for (b = a + 1; b <= cnt; b++) if (pr[b] < pr[a]) { t = pr[a]; pr[a] = pr[b]; pr[b] = t; t = r[a]; r[a] = r[b]; r[b] = t }
        for (a = 1; a <= cnt; a++) {
          split(r[a], f, ","); p = f[2] + 0; t = f[5] + 0
          e = (t > 0 ? (mode == "strong" ? t0 * p0 / (t * p) : t0 / t) : 0)
          printf "| %s | %d | %d | %d | %.3f | %.3f | %.1f %% |\n", mode, p, f[3], f[4], t, f[6], 100 * e
        }
      }
    }' "$csv" >"$md"
  cat "$md"
  log "wrote $md"
}

if [[ ${1:-} == --report ]]; then
  report "${2:?usage: scaling.sbatch --report <out_dir>}"
  exit
fi
usage="usage: scaling.sbatch <strong|weak> <out_dir> <nx,ny,nz> <steps> [options_file|-] [ballast_dem options...]"
mode=${1:?$usage} out=${2:?$usage} lattice=${3:?$usage} steps=${4:?$usage}
shift 4
opts=-
if [[ $# -gt 0 && ${1:0:1} != - || ${1:-} == - ]]; then opts=$1; shift; fi
[[ $mode == strong || $mode == weak ]] || die "mode $mode: strong or weak"
IFS=, read -r nx ny nz <<<"$lattice"
[[ $nx =~ ^[1-9][0-9]*$ && $ny =~ ^[1-9][0-9]*$ && $nz =~ ^[1-9][0-9]*$ ]] || die "lattice $lattice: nx,ny,nz"
np=$(ballast_np)
[[ $mode == weak ]] && nx=$((nx * np))
mkdir -p "$out/${mode}_np$np" || die "cannot create $out"
file_opt=()
if [[ $opts != - ]]; then
  [[ -r $opts ]] || die "options file $opts not readable"
  file_opt=(-options_file "$opts")
fi
s=0.0101
box=$(awk -v s=$s -v nx="$nx" -v ny="$ny" -v nz="$nz" 'BEGIN { printf "%.6g,%.6g,%.6g", nx * s, ny * s, (nz + 4) * s }')
physics=(-contact_kn 5e4 -contact_ks 3.3e4 -contact_damping_ratio 0.2 -time_gravity 0,0,-40 -time_dt 1e-5)
scene=(-input_generate lattice -input_lattice "$nx,$ny,$nz" -input_spacing $s -input_origin 0.00505,0.00505,0.0051
       -input_radius_min 0.0035 -input_radius_max 0.005 -input_jitter 0.0003 -input_seed 3 -input_velocity_noise 0.3
       -box_lo 0,0,0 -box_hi "$box" -time_steps "$steps"
       -output_dir "$out/${mode}_np$np" -output_snapshots false -output_series_every "$steps" -checkpoint_at_end false)
logf=$out/${mode}_np$np.log
log "$mode scaling: $np ranks, lattice $nx,$ny,$nz ($((nx * ny * nz)) spheres), $steps steps"
launch --log "$logf" "$np" "${physics[@]}" "${file_opt[@]}" "${scene[@]}" "$@"
rc=$?
[[ $rc -eq 0 ]] || exit "$rc"
line=$(grep -m 1 '^done: ' "$logf") || die "no summary line in $logf"
read -r st sec mps bodies < <(sed -E 's/^done: ([0-9]+) steps in ([0-9.]+) s \(([0-9.]+) Mparticle-steps\/s\), ([0-9]+) bodies.*/\1 \2 \3 \4/' <<<"$line")
[[ -f $out/results.csv ]] || echo "mode,ranks,bodies,steps,seconds,mparticle_steps_per_s,job" >>"$out/results.csv"
echo "$mode,$np,$bodies,$st,$sec,$mps,${SLURM_JOB_ID:-local}" >>"$out/results.csv"
log "result: $mode,$np,$bodies,$st,$sec,$mps"
