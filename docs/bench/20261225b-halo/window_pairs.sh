#!/bin/bash
# The stone box window of issue 18 (30,000 steps from the bed: the last settling steps, the bonding
# at step 910,729 and the start of the ramp), alternated between builds and rank counts.
#   BED=<bed folder> window_pairs.sh CASE OUTDIR "NP:BINDIR NP:BINDIR ..." REPEATS
# prints per run the time loop's seconds and DEMHaloFwd's (max over ranks).
cd "$(dirname "$0")/../../.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
case=$1 pre=$2 specs=$3 rep=$4
for r in $(seq 1 $rep); do
 for spec in $specs; do
  np=${spec%%:*}; bin=${spec#*:}; out=$pre/${case}_$(basename $bin)_np${np}_$r
  rm -rf $out
  BUILD=$bin bash scripts/run_case.sh $case ${BED:?set BED to a bed folder of scripts/prepare_bed.sh --sleeper} $out --np $np --cycles 1 -- -output_progress_every 10000 -output_snapshot_every 0 -checkpoint_every 0 -checkpoint_at_end true -train_ramp 0.005 -train_hold 0.005 -train_stop_at_end false -time_steps 934000 -log_view > $out.log 2>&1
  t=$(grep -o "done: 30000 steps in [0-9.]* s" $out/run.log | awk '{print $5}')
  h=$(awk '/Event Stage 2: TimeLoop/{f++} f==1 && /^DEMHaloFwd/{print $4}' $out/run.log)
  echo "$case np=$np $(basename $bin) run $r: loop $t s halo $h"
 done
done
