#!/usr/bin/env bash
# Glue-density sensitivity (issue 19 item 4) on the demo's quarter box: rho_g 1000/1100/1200 x glue33/glue48, 10 cycles
cd /work/main
export BUILD=/work/runs/bin_opts OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
for rho in 1100 1000 1200; do
  for c in glue48 glue33; do
    out=/work/runs/density/${c}_rho$rho
    [ -f $out/case.txt ] && grep -q "cycles done" $out/case.txt 2>/dev/null && continue
    echo "[$(date +%T)] $c rho $rho"
    bash scripts/run_case.sh $c /work/runs/demo_bed $out --np 1 --cycles 10 --scale 0.25 -- -time_safety 0.4 -glue_density $rho -output_progress_seconds 60 > $out.log 2>&1
    echo "[$(date +%T)] $c rho $rho rc $?"
  done
done
