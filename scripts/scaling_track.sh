#!/usr/bin/env bash
# Strong and weak scaling of the track model (docs/scaling.md), end to end on this machine:
#  1. scenes: periodic track sections from ballast_track (STRONG sleepers; WEAK_PER_RANK x np
#     sleepers for each np of the weak runs), each prepared once on PREP_NP ranks: the spheres
#     settle under gravity (PREP_GRAVITY, local damping 0.5) with the sleepers seated (SEAT N
#     each) until at rest (kinetic energy < PREP_REST x potential) or PREP_STEPS steps, checkpointed (with the glue options but no bonds, so the halo has
#     room for the bonds the runs form);
#  2. runs: the prepared scene restarted on np ranks under the travelling train load with the bed
#     glued (GLUE kg/m^3, revised model, bonds formed at the restart), STEPS steps, -log_view kept;
#     wall time of the time loop ("done: N steps in T s"), the median of REPS repetitions;
#  3. a bitwise check: the strong scene's final state on every np of NPS and CHECK_NP
#     (oversubscribed: correctness only, not timed) must be identical (cmp of the final dumps);
#  4. the S1 benchmark scene on 2 ranks in the same session, for particle-steps per second per
#     particle (S1_STEPS steps);
#  5. OUT/scaling.md (tables) and OUT/runs.csv (every run).
#
#   scripts/scaling_track.sh OUT
# Environment (defaults: the study of docs/scaling.md; regression.scaling uses a tiny set):
#   BUILD=build NPS="1 2" CHECK_NP=4 REPS=3 STRONG=4 WEAK_PER_RANK=2 STEPS=2000 PREP_STEPS=20000 PREP_REST=1e-3
#   PREP_NP=2 PREP_GRAVITY=-98.1 SEAT=4000 GLUE=48 S1_STEPS=40000 MPIRUN=mpirun
#   TRACK_ARGS="" (more ballast_track arguments, e.g. "--sleeper-size 0.2,0.4,0.06 --radius 12mm,15mm")
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:?usage: scripts/scaling_track.sh OUT}
BUILD=${BUILD:-build}
BIN=$(readlink -f "$BUILD/ballast_dem")
TRACK=$(readlink -f "$BUILD/ballast_track")
NPS=${NPS:-1 2}
CHECK_NP=${CHECK_NP:-4}
REPS=${REPS:-3}
STRONG=${STRONG:-4}
WEAK_PER_RANK=${WEAK_PER_RANK:-2}
STEPS=${STEPS:-2000}
PREP_STEPS=${PREP_STEPS:-20000}
PREP_NP=${PREP_NP:-2}
PREP_GRAVITY=${PREP_GRAVITY:--98.1}
PREP_REST=${PREP_REST:-1e-3}
SEAT=${SEAT:-4000}
GLUE=${GLUE:-48}
S1_STEPS=${S1_STEPS:-40000}
MPIRUN=${MPIRUN:-mpirun}
read -r -a TRACK_EXTRA <<<"${TRACK_ARGS:-}"
export OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1} OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}
export OMPI_MCA_rmaps_base_oversubscribe=${OMPI_MCA_rmaps_base_oversubscribe:-1}
mkdir -p "$OUT/logs"
OUT=$(readlink -f "$OUT")
CSV=$OUT/runs.csv
echo "kind,np,sleepers,bodies,rep,steps,loop_s,mpsteps_per_s" > "$CSV"

# prepare <name> <sleepers>: generate and settle a periodic section in OUT/<name>.
prepare() {
  local name=$1 n=$2 dir=$OUT/$1
  if [[ -f $dir/prep/checkpoint.h5 ]]; then return; fi  # resumable
  "$TRACK" --out "$dir" --sleepers "$n" --periodic "${TRACK_EXTRA[@]}" >"$OUT/logs/${name}_generate.txt"
  (cd "$dir" && "$MPIRUN" -np "$PREP_NP" "$BIN" -options_file track.opts -track_sleeper_force "0,0,-$SEAT" \
     -time_gravity "0,0,$PREP_GRAVITY" -time_local_damping 0.5 -contact_damping_ratio 0.3 -time_steps "$PREP_STEPS" \
     -bond_model revised -glue_amount "$GLUE" -bond_create never -time_stop_at_rest "$PREP_REST" -time_rest_check_every 500 \
     -output_dir prep -output_snapshots false -output_series_every 1000 >"$OUT/logs/${name}_prep.txt" 2>&1)
}

# measure <kind> <name> <np> <rep>: the loaded, glued section for STEPS steps on np ranks.
measure() {
  local kind=$1 name=$2 np=$3 rep=$4 dir=$OUT/$2
  local log=$OUT/logs/${kind}_${name}_np${np}_r${rep}.txt
  local prep_steps
  prep_steps=$(sed -n 's/^done: \([0-9]*\) steps.*/\1/p' "$OUT/logs/${name}_prep.txt")
  (cd "$dir" && "$MPIRUN" -np "$np" "$BIN" -options_file track.opts -checkpoint_restart prep/checkpoint.h5 \
     -train_load -train_ramp 0.01 -track_sleeper_force 0,0,0 -bond_model revised -glue_amount "$GLUE" -bond_modulus 39e6 \
     -bond_create start -contact_damping_ratio 0.15 -time_steps $((prep_steps + STEPS)) -output_dir "run_np${np}_r${rep}" \
     -output_snapshots false -output_series_every 100000 -checkpoint_file "$dir/final_np${np}_r${rep}.h5" \
     -log_view >"$log" 2>&1)
  local loop bodies
  loop=$(sed -n 's/^done: [0-9]* steps in \([0-9.]*\) s.*/\1/p' "$log")
  bodies=$(sed -n 's/^done: .*), \([0-9]*\) bodies.*/\1/p' "$log")
  local sl
  sl=$(sed -n 's/^-track_sleepers //p' "$dir/track.opts")
  echo "$kind,$np,$sl,$bodies,$rep,$STEPS,$loop,$(awk -v b="$bodies" -v s="$STEPS" -v l="$loop" 'BEGIN{printf "%.4f", b*s/l/1e6}')" >> "$CSV"
  echo "$kind $name np$np rep$rep: $loop s ($bodies bodies)"
}

prepare strong "$STRONG"
for np in $NPS; do prepare "weak$np" $((WEAK_PER_RANK * np)); done
for rep in $(seq 1 "$REPS"); do
  # Alternate the order of the rank counts between repetitions (machine drift).
  order=$NPS
  (( rep % 2 == 0 )) && order=$(echo "$NPS" | tr ' ' '\n' | tac | tr '\n' ' ')
  for np in $order; do measure strong strong "$np" "$rep"; done
  for np in $order; do measure weak "weak$np" "$np" "$rep"; done
done
# Correctness on more ranks than cores (not timed).
measure check strong "$CHECK_NP" 1
# Every body's position, velocity, spin, force and torque, sorted by id, bit for bit.
bitwise=$(/usr/bin/python3 - "$OUT/strong" $NPS $CHECK_NP <<'PY'
import sys
import h5py, numpy as np
d, nps = sys.argv[1], sys.argv[2:]
def state(np_):
    with h5py.File(f"{d}/final_np{np_}_r1.h5") as f:
        b = f["bodies"]
        order = np.argsort(b["gid"][...].ravel())
        return np.concatenate([b[k][...].reshape(len(order), -1)[order] for k in ("position", "velocity", "spin", "force", "torque")], axis=1)
ref = state(nps[0])
bad = [n for n in nps[1:] if not np.array_equal(ref.view(np.uint64), state(n).view(np.uint64))]
print("identical" if not bad else "DIFFERENT on " + ",".join(bad))
PY
)
# S1 on 2 ranks, this session (its particle file lives beside the repository, ../shared/bench).
s1=""
if [[ $S1_STEPS -gt 0 && -f ../shared/bench/particles_S1.txt ]]; then
  "$MPIRUN" -np 2 "$BIN" -options_file inputs/bench/s1_settle.opts -time_steps "$S1_STEPS" -output_dir "$OUT/s1" \
    -output_snapshots false -output_final_dump "$OUT/s1_dump.txt" >"$OUT/logs/s1_np2.txt" 2>&1
  s1=$(sed -n 's/^done: [0-9]* steps in [0-9.]* s (\([0-9.]*\) Mparticle-steps\/s).*/\1/p' "$OUT/logs/s1_np2.txt")
fi

/usr/bin/python3 - "$CSV" "$OUT/scaling.md" "$bitwise" "$s1" "$CHECK_NP" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
out, bitwise, s1, check_np = sys.argv[2], sys.argv[3], float(sys.argv[4] or "nan"), sys.argv[5]
def med(kind, np):
    t = [float(r["loop_s"]) for r in rows if r["kind"] == kind and int(r["np"]) == np]
    return statistics.median(t) if t else float("nan"), len(t)
def first(kind, np, col):
    return next(r[col] for r in rows if r["kind"] == kind and int(r["np"]) == np)
nps = sorted({int(r["np"]) for r in rows if r["kind"] == "strong"})
L = ["# Track model scaling", "",
     f"Strong: one periodic section of {first('strong', nps[0], 'sleepers')} sleepers, {first('strong', nps[0], 'bodies')} bodies, "
     f"{first('strong', nps[0], 'steps')} steps of the loaded, glued track; median of {med('strong', nps[0])[1]} runs.", "",
     "| ranks | loop [s] | Mparticle-steps/s | speed-up | efficiency |", "|---|---|---|---|---|"]
t1 = med("strong", nps[0])[0] * nps[0]
for np in nps:
    t, _ = med("strong", np)
    b, s = int(first("strong", np, "bodies")), int(first("strong", np, "steps"))
    L.append(f"| {np} | {t:.2f} | {b * s / t / 1e6:.3f} | {t1 / t:.2f} | {100 * t1 / (np * t):.0f} % |")
L += ["", "Weak: sections of sleepers proportional to the ranks.", "",
      "| ranks | sleepers | bodies | loop [s] | Mparticle-steps/s | efficiency |", "|---|---|---|---|---|---|"]
w1 = None
for np in sorted({int(r["np"]) for r in rows if r["kind"] == "weak"}):
    t, _ = med("weak", np)
    b, s = int(first("weak", np, "bodies")), int(first("weak", np, "steps"))
    rate = b * s / t / np
    w1 = w1 or rate
    L.append(f"| {np} | {first('weak', np, 'sleepers')} | {b} | {t:.2f} | {b * s / t / 1e6:.3f} | {100 * rate / w1:.0f} % |")
top = max(nps)
t, _ = med("strong", top)
b, s = int(first("strong", top, "bodies")), int(first("strong", top, "steps"))
L += ["", f"Final states on 1, {', '.join(str(n) for n in nps[1:])} and {check_np} ranks (oversubscribed, untimed): **{bitwise}**.", ""]
if s1 == s1:
    L.append(f"Particle-steps per second on {top} ranks: track {b * s / t / 1e6:.3f} M, scene S1 (same session) {s1:.3f} M: "
             f"ratio {b * s / t / 1e6 / s1:.2f}.")
else:
    L.append(f"Particle-steps per second on {top} ranks: track {b * s / t / 1e6:.3f} M; scene S1 not run (S1_STEPS=0 or "
             "../shared/bench/particles_S1.txt missing).")
open(out, "w").write("\n".join(L) + "\n")
print("\n".join(L))
PY
[[ $bitwise == identical ]]
