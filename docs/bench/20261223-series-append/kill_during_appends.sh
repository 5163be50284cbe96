#!/bin/bash
# SIGKILL a 1-rank run that writes a series row every step at a random moment; is series.h5 readable,
# and is it a prefix of series.csv?
BIN=${BIN:-build/ballast_dem}
SCENE=(-input_generate lattice -input_lattice 10,8,6 -input_spacing 0.0101 -input_origin 0.00505,0.00505,0.0051
       -input_radius_min 0.0035 -input_radius_max 0.005 -input_jitter 0.0003 -input_seed 3 -input_velocity_noise 0.3
       -box_lo 0,0,0 -box_hi 0.101,0.0808,0.1 -contact_kn 5e4 -contact_ks 3.3e4 -contact_damping_ratio 0.2
       -time_gravity 0,0,-40 -time_dt 1e-5 -time_steps 1000000 -output_snapshots false -output_series_every 1 -checkpoint_at_end false)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
for k in $(seq 1 ${1:-20}); do
  rm -rf out$k
  $BIN "${SCENE[@]}" -output_dir out$k > log$k 2>&1 &
  pid=$!
  sleep $(python3 -c "import random; print(round(random.uniform(1.5, 4.0), 3))")
  kill -9 $pid; wait $pid 2>/dev/null
  /usr/bin/python3 - out$k <<'PY'
import csv, sys, h5py, numpy as np
d = sys.argv[1]
rows = list(csv.reader(open(d + "/series.csv")))
cols, v = rows[0], np.array(rows[1:], dtype=float)
try:
    f = h5py.File(d + "/series.h5", "r")
    n = f["step"].shape[0]
    same = all(np.array_equal(f[c][...], v[:n, i], equal_nan=True) for i, c in enumerate(cols))
    print(f"{d}: readable, {n} of {len(v)} rows, prefix {'equal' if same else 'DIFFERS'}")
except Exception as e:
    print(f"{d}: UNREADABLE ({type(e).__name__}: {str(e)[:80]}), csv {len(v)} rows")
PY
done
