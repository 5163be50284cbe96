#!/bin/bash
# measure.sh BIN NAME STEPS: bytes written to series.h5* by rank 0 (1 rank), -output_series_every 1
BIN=$1; NAME=$2; N=$3
rm -rf $NAME; mkdir -p $NAME
SCENE=(-input_generate lattice -input_lattice 10,8,6 -input_spacing 0.0101 -input_origin 0.00505,0.00505,0.0051
       -input_radius_min 0.0035 -input_radius_max 0.005 -input_jitter 0.0003 -input_seed 3 -input_velocity_noise 0.3
       -box_lo 0,0,0 -box_hi 0.101,0.0808,0.1 -contact_kn 5e4 -contact_ks 3.3e4 -contact_damping_ratio 0.2
       -time_gravity 0,0,-40 -time_dt 1e-5 -time_steps $N -output_snapshots false -output_series_every 1 -checkpoint_at_end false)
/usr/bin/time -f "%e s" strace -f -e trace=openat,write,pwrite64,pwritev -e signal=none -o $NAME/trace $BIN "${SCENE[@]}" -output_dir $NAME/out > $NAME/log 2>&1
tail -1 $NAME/log
python3 - $NAME/trace <<'PY'
import re, sys
fds = {}; total = {}
for line in open(sys.argv[1]):
    m = re.search(r'openat\(.*?"([^"]+)".*\) = (\d+)', line)
    if m: fds[m.group(2)] = m.group(1); continue
    m = re.search(r'(?:write|pwrite64|pwritev)\((\d+),.* = (\d+)$', line)
    if m:
        name = fds.get(m.group(1), '?')
        key = 'series.h5' if 'series.h5' in name else ('series.csv' if 'series.csv' in name else 'other')
        total[key] = total.get(key, 0) + int(m.group(2))
print(total)
PY
