#!/usr/bin/env bash
# The track scene end to end (docs/track.md): ballast_track writes a 4-sleeper section; an
# independent Python check of its profile (every sphere inside the trapezoid and off the sleepers,
# the sleepers where asked, the box as wide as the toe); the engine runs it on 2 ranks with the
# per-contact output limited in volume (cadence, region, field groups) and its series has one
# column group per sleeper; a wrong box length is refused naming the options.
#
#   bash test_track_scene.sh <path/to/ballast_dem> [work_dir]
set -u
. "$(dirname "$0")/common.sh"
PY=${DEM_H5PY_PYTHON:-/usr/bin/python3}
TRACK=$(dirname "$BIN")/ballast_track
(cd "$WORK" && rm -rf scene run ./*.log)

"$TRACK" --out "$WORK/scene" --sleepers 4 --spacing 0.5 --sleeper-size 0.2,0.8,0.08 --depth-under 0.1 --shoulder 0.15 \
  --slope 1.5 --radius 18mm,22mm --seed 7 >"$WORK/track.log" 2>&1
check generator_exits_0 test $? = 0
check generator_reports grep -q "4 sleepers" "$WORK/track.log"

"$PY" - "$WORK/scene" <<'PYEOF'
import math, sys
import numpy as np
d = sys.argv[1]
opts = {}
for line in open(d + "/track.opts"):
    if line.startswith("-"):
        k, *v = line.split()
        opts[k] = v[0] if v else ""
vec = lambda k: [float(x) for x in opts[k].split(",")]
ok = True
def check(name, cond, detail=""):
    global ok
    ok &= bool(cond)
    print(("PASS " if cond else "FAIL ") + name + ("" if cond else ": " + detail))
N, s = int(opts["-track_sleepers"]), float(opts["-track_spacing"])
W, L, H = vec("-track_sleeper_size")
bottom, c, crest, slope = (float(opts[k]) for k in ("-track_sleeper_bottom", "-track_crest_halfwidth", "-track_crest_height", "-track_slope"))
hi = vec("-box_hi")
check("four_sleepers_at_0.5m", N == 4 and s == 0.5 and abs(hi[0] - 2.0) < 1e-12, f"{N} {s} {hi}")
check("sleeper_size", (W, L, H) == (0.2, 0.8, 0.08))
check("crest_is_half_length_plus_shoulder", abs(c - (0.4 + 0.15)) < 1e-12 and abs(crest - (bottom + H)) < 1e-12, f"{c} {crest}")
toe = c + slope * crest
check("box_as_wide_as_the_toe", abs(hi[1] - 2 * toe) < 1e-12, f"{hi[1]} vs {2 * toe}")
p = np.loadtxt(d + "/particles.txt")
x, y, z, r = p.T
cy = toe
check("spheres", len(p) > 3000, f"{len(p)}")
check("radii_in_range", r.min() >= 0.018 - 1e-15 and r.max() <= 0.022 + 1e-15)
# Inside the trapezoid: |y - cy| <= c + slope (crest - z) by r / cos(slope angle) at least.
half = c + slope * (crest - z)
check("inside_the_slopes", np.all(half - np.abs(y - cy) >= r * math.sqrt(1 + slope ** 2) - 1e-12))
check("above_the_floor_below_the_crest", np.all(z - r >= 0) and np.all(z + r <= crest + 1e-12))
# Distance to the nearest sleeper and the column above it (a box unbounded upwards) >= r.
dx = np.abs(x - (np.clip(np.floor(x / s), 0, N - 1) + 0.5) * s)
ex, ey, ez = np.maximum(dx - W / 2, 0), np.maximum(np.abs(y - cy) - L / 2, 0), np.maximum(bottom - z, 0)
on = np.sqrt(ex ** 2 + ey ** 2 + ez ** 2) < r
check("none_in_or_on_a_sleeper", not on.any(), f"{on.sum()} spheres")
check("ballast_under_every_sleeper", all(((np.abs(x - (j + 0.5) * s) < W / 2) & (z < bottom)).sum() > 20 for j in range(N)))
sys.exit(0 if ok else 1)
PYEOF
check profile_checks test $? = 0

# 2 ranks, 5000 steps: the spheres fall under strong gravity slowed by local damping, each sleeper
# is pushed onto them by a seating force; contacts only every 2000 steps, only in
# the first sleeper bay and only the energy fields.
(cd "$WORK/scene" && timeout 300 "$MPIRUN" -np 2 --oversubscribe "$BIN" -options_file track.opts -output_dir "$WORK/run" \
  -track_sleeper_mass 2 -track_sleeper_force 0,0,-400 -time_gravity 0,0,-200 -contact_damping_ratio 0.5 -time_local_damping 0.7 -time_steps 5000 \
  -output_snapshot_every 1000 -output_contacts_every 2000 -output_contacts_region 0,0,0,0.5,10,1 -output_contact_fields energy \
  -checkpoint_at_end false -output_series_every 100 >"$WORK/run.log" 2>&1)
check engine_exits_0 test $? = 0

"$PY" - "$WORK/run" <<'PYEOF'
import csv, sys
import h5py, numpy as np
d = sys.argv[1]
ok = True
def check(name, cond, detail=""):
    global ok
    ok &= bool(cond)
    print(("PASS " if cond else "FAIL ") + name + ("" if cond else ": " + detail))
rows = list(csv.DictReader(open(d + "/series.csv")))
cols = rows[0].keys()
check("series_has_each_sleeper", all(f"sleeper_{k}_z" in cols and f"sleeper_{k}_contact_force_z" in cols for k in range(4)))
check("no_fifth_sleeper", "sleeper_4_z" not in cols)
peak = [max(float(r[f"sleeper_{k}_contact_force_z"]) for r in rows) for k in range(4)]
check("every_sleeper_pressed_on_the_ballast", all(p > 50 for p in peak), str(peak))
at4000 = next(r for r in rows if r["step"] == "4000")
total = int(float(at4000["contacts_pair"])) + int(float(at4000["contacts_wall"]))
with h5py.File(d + "/snap_000001000.h5") as f:
    check("no_contacts_off_cadence", "contacts" not in f)
with h5py.File(d + "/snap_000004000.h5") as f:
    c = f["contacts"]
    pt = c["point"][...]
    check("contacts_on_cadence", len(pt) > 0, f"{len(pt)}")
    check("contacts_only_in_region", np.all(pt[:, 0] <= 0.5) and np.all(pt[:, 0] >= 0) and len(pt) < total, f"{len(pt)} of {total}")
    check("energy_fields_only", "strain_energy" in c and "slip_energy" in c and "normal_force" not in c and "normal" not in c,
          str(list(c.keys())))
sys.exit(0 if ok else 1)
PYEOF
check output_checks test $? = 0

# Stones (clumps) instead of spheres: templates from ballast_templates, inserted loose between the
# floor and the slopes with the sleepers lifted to where the loose bed puts them; the engine starts
# from it on 2 ranks with no overlap at step 0 (no contact and no wall contact before anything moves).
TEMPLATES=$(dirname "$BIN")/ballast_templates
"$TEMPLATES" --out "$WORK/tmpl" --cubic 2 --long 1 --flat 1 --seed 3 --spheres 5 >"$WORK/tmpl.log" 2>&1
check templates_exit_0 test $? = 0
"$TRACK" --out "$WORK/stones" --sleepers 2 --spacing 0.5 --sleeper-size 0.2,0.6,0.08 --depth-under 0.1 --shoulder 0.15 \
  --stones "$WORK/tmpl" --periodic >"$WORK/stones.log" 2>&1
check stone_track_exit_0 test $? = 0
check stone_track_reads_stones grep -q -- "^-input_stones stones.txt" "$WORK/stones/track.opts"
check sleepers_start_on_the_loose_bed grep -q -- "^-track_sleeper_bottom 0.2000000000000000" "$WORK/stones/track.opts"
(cd "$WORK/stones" && timeout 300 "$MPIRUN" -np 2 --oversubscribe "$BIN" -options_file track.opts -output_dir "$WORK/stones/run" \
  -track_sleeper_force 0,0,-50 -time_steps 300 -output_series_every 100 -output_snapshots false -checkpoint_at_end false \
  >"$WORK/stones_run.log" 2>&1)
check stone_track_engine_exit_0 test $? = 0
"$PY" - "$WORK/stones/run/series.csv" "$WORK/stones/stones.txt" <<'PYEOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
n = int(next(l for l in open(sys.argv[2]) if l.startswith("stones ")).split()[1])
ok = rows[0]["contacts_pair"] == "0" and rows[0]["contacts_wall"] == "0" and int(float(rows[-1]["bodies"])) == n and n > 100
print(("PASS" if ok else "FAIL") + f" stones_start_apart: {n} stones, step 0 contacts {rows[0]['contacts_pair']} + {rows[0]['contacts_wall']}")
sys.exit(0 if ok else 1)
PYEOF
check stones_checks test $? = 0
# The track's files describe themselves (issue 20 item 4): its series columns per sleeper, the
# snapshots with and without contacts.
"$PY" "$(dirname "$0")/h5_described.py" "$WORK"/run/*.h5 "$WORK"/stones/run/series.h5
check every_group_described_every_dataset_with_units test $? = 0

# The section must fill the box along x exactly.
(cd "$WORK/scene" && timeout 60 "$MPIRUN" -np 1 "$BIN" -options_file track.opts -box_hi 2.1,3,0.5 -time_steps 1 \
  -output_dir "$WORK/bad" >"$WORK/bad.log" 2>&1)
check bad_length_exits_nonzero test $? != 0
check bad_length_names_options grep -q "Options -track_sleepers 4 x -track_spacing 0.5 = 2.* m must equal the box length along x (-box_lo/-box_hi: 2.1 m)" "$WORK/bad.log"
"$TRACK" --out "$WORK/bad2" --sleepers 0 >"$WORK/bad2.log" 2>&1
check generator_refuses_zero_sleepers test $? = 2
check generator_names_option grep -q -- "--sleepers: bad value '0'" "$WORK/bad2.log"
echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
