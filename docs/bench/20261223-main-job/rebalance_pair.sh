cd /work/main
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
for rep in 1 2 3; do for imb in 1.05w; do
 d=/work/runs/rebal/p_${imb}_$rep; mkdir -p $d
 mpirun -np 2 build/ballast_dem -options_file /work/runs/full_bed/bed.opts -options_file inputs/box/load_case.opts -options_file inputs/box/glue48.opts -domain_max_imbalance 1.05 -output_dir $d -checkpoint_every 0 -checkpoint_at_end false -output_snapshot_every 0 -output_progress_every 10000 -train_ramp 0.005 -train_hold 0.005 -train_stop_at_end false -time_steps 960000 -log_view > $d/log.txt 2>&1
 echo "$imb $rep $(grep -o 'done: .* s (' $d/log.txt)" >> /work/runs/rebal/pair.txt
done; done
