#!/bin/bash
# host two-process scaling: the same 1-rank glued demo-box run alone and two side by side (unbound)
cd /work/main
B=/work/runs/bin_rev2/ballast_dem
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_hwloc_base_binding_policy=none
bed=/work/runs/full_bed
step=904000
one() { d=/work/runs/host2/full_$1; mkdir -p $d; cd $d; /usr/bin/time -f "%e %U" -o time.txt mpirun -np 1 $B -options_file $bed/bed.opts -options_file /work/main/inputs/box/load_case.opts -options_file /work/main/inputs/box/glue48.opts \
  -checkpoint_restart $bed/bed.h5 -train_cycles 2 -train_ramp 0.002 -train_hold 0.003 -time_steps $((step+20000)) -output_snapshots false -output_series_every 1000 > log.txt 2>&1; cd - >/dev/null; }
for r in 1 2 3; do
  one alone_$r
  one pairA_$r & one pairB_$r & wait
done
for d in full_alone_* full_pairA_* full_pairB_*; do echo "$d $(cat /work/runs/host2/$d/time.txt)"; done
