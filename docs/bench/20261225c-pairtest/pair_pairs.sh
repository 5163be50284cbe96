#!/bin/bash
# pair_pairs.sh "BINDIR1 BINDIR2 ..." REPEATS: DEMContact and the total of S2 (3,000 steps, 1 rank) and, unless NOBOX=1, DEMContact and the loop of the full box window (glue 48, 30,000 steps, 1 rank; BED=<bed folder>), alternated between builds
cd "$(dirname "$0")/../../.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
for r in $(seq 1 $2); do for b in $1; do
  D=/tmp/pb_$(basename $b); rm -rf $D; mkdir -p $D
  s2=$($b/ballast_dem -options_file inputs/bench/s2_dense.opts -time_steps 3000 -output_dir $D -output_final_dump $D/fd.txt -log_view 2>&1 | awk '/^DEMContact  *3000/{c=$4} /^Time \(sec\)/{t=$3} END{print t, c}' | tr '\n' ' ')
  if [ -z "$NOBOX" ]; then
  BUILD=$b bash scripts/run_case.sh glue48 ${BED:?set BED to a bed folder of scripts/prepare_bed.sh --sleeper} $D/box --np 1 --cycles 1 -- -output_progress_every 10000 -output_snapshot_every 0 -checkpoint_every 0 -checkpoint_at_end true -train_ramp 0.005 -train_hold 0.005 -train_stop_at_end false -time_steps 934000 -log_view > $D/box.log 2>&1
  box=$(awk '/Event Stage 2: TimeLoop/{f++} f==1 && /^DEMContact/{print $4}' $D/box/run.log; grep -o "done: 30000 steps in [0-9.]* s" $D/box/run.log | awk '{print $5}')
  fi
  echo "$(basename $b) r$r: S2 total/contact $s2 | box contact/loop $(echo $box | tr '\n' ' ')"
done; done
