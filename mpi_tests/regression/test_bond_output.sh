#!/usr/bin/env bash
# Per-bond output and bond creation at a step, end to end on 2 ranks: a glued lattice under a
# bonded sleeper is bonded at step 200 (-bond_create step); the final snapshot's /bonds group must
# hold every bond once, with the spec §4 geometry (BB-N area pi rho^2(D - g), BS-N groups of 7
# sub-bonds of radius rho_p(D - g)/3), and its strain energies must add up to the series'
# bond_strain; the classic model on the same bed bonds the same pairs with r = lambda min(R). Every
# HDF5 file of the run describes itself (h5_described.py).
#
#   bash test_bond_output.sh <path/to/ballast_dem> [work_dir]
set -u
. "$(dirname "$0")/common.sh"
(cd "$WORK" && rm -rf revised classic ./*.log)
PY=${DEM_H5PY_PYTHON:-/usr/bin/python3}


# 6 x 6 x 3 spheres of radius 10 mm, 0.1 mm apart (BB-N bonds), a sleeper 0.2 mm above the top
# layer (BS-N groups), D = 0.5 mm, gravity, damping 0.15.
R=0.01
SCENE=(-input_generate lattice -input_lattice 6,6,3 -input_spacing 0.0201 -input_origin 0.01005,0.01005,0.0101
       -input_radius_min $R -input_radius_max $R -box_lo 0,0,0 -box_hi 0.1206,0.1206,0.12
       -sleeper_enable -sleeper_center 0.0603,0.0603,0.0705 -sleeper_size 0.0804,0.0804,0.02 -sleeper_mass 20
       -sleeper_free z -contact_damping_ratio 0.15 -glue_critical_size 0.0005 -bond_create step -bond_create_step 200
       -time_steps 1000 -output_series_every 100 -checkpoint_at_end false)
# The top layer: z = 0.0101 + 2 * 0.0201 = 0.0503, top at 0.0603; sleeper bottom at 0.0605 over the 4 x 4
# inner spheres (the outer ones are 4.3 mm from its edges): 252 BB-N bonds, 16 BS-N groups.
for model in revised classic; do
  # The revised run also writes its final checkpoint: every kind of file is checked below.
  more=()
  [[ $model = revised ]] && more=(-checkpoint_at_end true -checkpoint_file "$WORK/$model/checkpoint.h5")
  timeout 300 "$MPIRUN" -np 2 --oversubscribe "$BIN" "${SCENE[@]}" -bond_model $model -output_dir "$WORK/$model" \
    "${more[@]}" >"$WORK/$model.log" 2>&1
  check "${model}_run_exits_0" test $? = 0
  check "${model}_bonded_at_step_200" grep -q "bonds ($model model) at step 200: BB-C 0, BB-N 252, BS-C 0, BS-N 16" "$WORK/$model.log"
done

"$PY" - "$WORK" <<'PYEOF'
import glob, math, sys
import h5py, numpy as np
work = sys.argv[1]
R, D, g, gs = 0.01, 0.0005, 0.0001, None
ok = True
def check(name, cond, detail=""):
    global ok
    print(("PASS " if cond else "FAIL ") + name + ("" if cond else ": " + detail))
    ok &= bool(cond)
def lens_rho2(r1, r2, lam):
    L = r1 + r2 - lam
    a1 = lam * (2 * r2 - lam) / (2 * L)
    return 2 * r1 * a1 - a1 * a1
for model in ("revised", "classic"):
    snap = sorted(glob.glob(f"{work}/{model}/snap_*.h5"))[-1]
    with h5py.File(snap, "r") as f:
        b = {k: f["bonds"][k][...] for k in f["bonds"]}
    rows = [l.strip().split(",") for l in open(f"{work}/{model}/series.csv")]
    col = {n: i for i, n in enumerate(rows[0])}
    last = [float(x) for x in rows[-1]]
    keys = set(zip(b["lo"].ravel(), b["hi"].ravel(), b["sub"].ravel(), b["face"].ravel()))
    check(f"{model}_each_bond_once", len(keys) == len(b["lo"]), f"{len(keys)} keys, {len(b['lo'])} rows")
    groups = int(np.sum(b["sub"].ravel() == 0))
    check(f"{model}_rows_match_series_count", groups == int(last[col["bonds"]]), f"{groups} vs {last[col['bonds']]}")
    e = float(np.sum(b["strain_energy"]))
    want = last[col["bond_strain"]]
    check(f"{model}_strain_sums_to_series", abs(e - want) <= 1e-9 * abs(want) and want > 0, f"{e} vs {want}")
    t = b["type"].ravel()
    pair = t == 1
    wall = t == 3
    check(f"{model}_types", np.all(pair | wall) and pair.sum() == 252, f"types {np.unique(t)}")
    area = b["area"].ravel()
    if model == "revised":
        want_pair = math.pi * lens_rho2(R, R, D - g)
        check("revised_bbn_area", np.allclose(area[pair], want_pair, rtol=1e-9), f"{area[pair][:3]} vs {want_pair}")
        rk = math.sqrt(2 * R * (D - 0.0002) - (D - 0.0002) ** 2) / 3
        check("revised_bsn_seven_sub_bonds", wall.sum() == 16 * 7 and np.allclose(area[wall], math.pi * rk * rk, rtol=1e-6),
              f"{wall.sum()} rows, area {area[wall][:2]} vs {math.pi * rk * rk}")
        pts = b["point"][...][wall]
        check("revised_bsn_points_in_the_face_plane", np.allclose(pts[:, 2], pts[0, 2], atol=1e-9))
        kn = b["normal_stiffness"].ravel()
        check("revised_bbn_stiffness", np.allclose(kn[pair], 39e6 / ((D + g) / 2), rtol=1e-9))
    else:
        check("classic_area", np.allclose(area, math.pi * R * R, rtol=1e-12), f"{area[:3]}")
        check("classic_bsn_single", wall.sum() == 16)
        kn = b["normal_stiffness"].ravel()
        check("classic_stiffness", np.allclose(kn[pair], 39e6 / (2 * R), rtol=1e-12) and np.allclose(kn[wall], 39e6 / R, rtol=1e-12))
sys.exit(0 if ok else 1)
PYEOF
check python_checks test $? = 0

# Self-describing files (issue 20 item 4): a description on every group, units on every dataset of
# the series, the snapshots (bonds, sleeper faces) and the checkpoint.
"$PY" "$(dirname "$0")/h5_described.py" "$WORK"/revised/*.h5
check every_group_described_every_dataset_with_units test $? = 0
echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
