#!/usr/bin/env bash
# Crash safety of checkpoints and exactness of restarts, end to end with the real executable:
#  1. SIGKILL during the second checkpoint write (between the complete temporary file and the
#     rename) leaves the first checkpoint intact; restarting from it on another rank count gives
#     the final state of the uninterrupted run (text dump byte for byte, full state bitwise).
#  2. SIGTERM to the ranks of a running job (as a batch system sends it): a checkpoint is written,
#     the job exits 0, and a restart from that checkpoint again reproduces the uninterrupted run.
#     SIGTERM to one rank only stops the whole job the same way, and so do SIGTERMs every 10 ms.
#  3. Resuming a run that had already reached -time_steps (twice): no step runs and series.csv and
#     series.h5 stay the uninterrupted run's, row for row.
#  4. A row at every step for 3000 steps: series.h5 and series.csv hold the same 3001 rows.
#  Also: the same run on 4 ranks has the same state bits as on 2 (the rank count's bookkeeping is
#  apart, in /rank_dependent), and a format-4 checkpoint is still read.
#  Signals go to the ranks, not to mpirun: Open MPI's mpirun forwards a SIGTERM but SIGKILLs the
#  ranks odls_base_sigkill_timeout (1 s) later, usually before the checkpoint is committed.
#
#   bash test_kill_restart.sh <path/to/ballast_dem> [work_dir]
set -u

. "$(dirname "$0")/common.sh"
# Only what this script writes is removed from an existing work folder.
(cd "$WORK" && rm -rf ref ref4 kill restart term restart_term restart_v4 term1 term_burst restart_burst series1 ./*.log)
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
PY=${DEM_H5PY_PYTHON:-/usr/bin/python3}
TOOL="$HERE/checkpoint_tool.py"

N=20000   # steps of every run
K=5000    # checkpoint interval of the killed run: checkpoints at K (kept) and 2K (killed)
STALL=3   # -checkpoint_debug_stall [s]
# ~480 spheres rain into a box under strong gravity and settle: contacts, rebuilds, migration and a
# repartition on 2 ranks (the settle scene of mpi_tests/comm/test_parallel.cpp, shrunk).
SCENE=(-input_generate lattice -input_lattice 10,8,6 -input_spacing 0.0101 -input_origin 0.00505,0.00505,0.0051
       -input_radius_min 0.0035 -input_radius_max 0.005 -input_jitter 0.0003 -input_seed 3 -input_velocity_noise 0.3
       -box_lo 0,0,0 -box_hi 0.101,0.0808,0.1 -contact_kn 5e4 -contact_ks 3.3e4 -contact_damping_ratio 0.2
       -time_gravity 0,0,-40 -time_dt 1e-5 -time_steps $N -domain_check_every 3
       -output_snapshots false -output_series_every 1000000)

IGNORE=${DEM_KILL_RESTART_IGNORE-}  # nothing is ignored: the restart reproduces every checkpoint field

finish() {
  echo "$PASS passed, $FAIL failed"
  [[ $FAIL -eq 0 ]]
  exit
}
log_tail() { grep -v "Configure options" "$1" | tail -n 12 | sed 's/^/    /'; }

# run <log> <np> <args...>: foreground run, returns mpirun's exit code.
run() {
  local log=$1 np=$2
  shift 2
  timeout 300 "$MPIRUN" -np "$np" --oversubscribe "$BIN" "${SCENE[@]}" "$@" >"$log" 2>&1
  local rc=$?
  if [[ $rc -ne 0 ]]; then
    echo "  run failed (rc $rc): $log"
    log_tail "$log"
  fi
  return $rc
}

# wait_for <seconds> <command...>: poll every 50 ms until the command succeeds.
wait_for() {
  local deadline=$((SECONDS + $1))
  shift
  while ! "$@"; do
    [[ $SECONDS -ge $deadline ]] && return 1
    sleep 0.05
  done
}

# The pids of a background mpirun and of its direct children (the ranks). Open MPI puts every rank
# in a process group of its own, so killing mpirun's group alone would leave the ranks running.
job_pids() { echo "$1" $(pgrep -P "$1"); }
alive() { local p; for p in "$@"; do kill -0 "$p" 2>/dev/null && return 0; done; return 1; }
not_alive() { ! alive "$@"; }
dump_step() { sed -n 2p "$1"; }
ckpt_step() { "$PY" "$TOOL" step "$1" 2>/dev/null; }

cd "$WORK"
echo "ballast_dem: $BIN"
echo "work folder: $WORK"
echo "scene: 480 spheres, $N steps of 1e-5 s; checkpoints every $K steps in the killed run"

# ---- (a) the reference: uninterrupted, 2 ranks ------------------------------------------------
t0=$SECONDS
check reference_run run ref.log 2 -output_dir ref -output_final_dump ref/ref.txt -checkpoint_at_end true \
  -checkpoint_file ref/final.h5
echo "  reference: $((SECONDS - t0)) s"
if [[ ! -s ref/ref.txt ]]; then echo "  no reference dump, giving up"; FAIL=$((FAIL + 1)); finish; fi
check reference_dump_at_step_$N test "$(dump_step ref/ref.txt)" = "$N"

# ---- (a') the same run on 4 ranks: every state field and root attribute the same bits --------
check reference_run_np4 run ref4.log 4 -output_dir ref4 -checkpoint_at_end true -checkpoint_file ref4/final.h5
check np4_state_bitwise_equal_np2 "$PY" "$TOOL" compare ref/final.h5 ref4/final.h5
check np4_rank_count_recorded_apart "$PY" -c "import h5py, sys
f = h5py.File(sys.argv[1], 'r')
sys.exit(0 if f['rank_dependent'].attrs['ranks'] == 4 and 'rebuilds' not in f.attrs else 1)" ref4/final.h5

# ---- (b) SIGKILL while the second checkpoint is being committed -------------------------------
mkdir -p kill
CK=kill/checkpoint.h5
setsid "$MPIRUN" -np 2 --oversubscribe "$BIN" "${SCENE[@]}" -output_dir kill -checkpoint_file "$CK" \
  -checkpoint_every $K -checkpoint_debug_stall $STALL -checkpoint_at_end false >kill.log 2>&1 &
MPI_PID=$!
t0=$SECONDS
first_ok=0
if wait_for 120 test -e "$CK.stalling"; then
  # The first write (step K) is complete in the temporary file and not yet renamed.
  if [[ -e "$CK.tmp" && ! -e "$CK" ]]; then first_ok=1; fi
  rm -f "$CK.stalling"
fi
check first_checkpoint_stalls_before_rename test $first_ok = 1
second=0
if wait_for 120 test -e "$CK.stalling"; then second=1; fi
PIDS=$(job_pids $MPI_PID)
kill -9 $PIDS 2>/dev/null
kill -9 -- -$MPI_PID 2>/dev/null  # and mpirun's group, should anything else be in it
wait $MPI_PID 2>/dev/null
wait_for 10 not_alive $PIDS || true
echo "  killed run: SIGKILL to pids $PIDS after $((SECONDS - t0)) s"
check killed_during_second_checkpoint test $second = 1
check killed_job_is_gone not_alive $PIDS
check killed_run_did_not_finish bash -c "! grep -q '^done:' kill.log"
check checkpoint_exists test -s "$CK"
check checkpoint_readable_hdf5 "$PY" -c "import h5py, sys; h5py.File(sys.argv[1], 'r').close()" "$CK"
step_ck=$(ckpt_step "$CK")
echo "  $CK: step ${step_ck:-unreadable}"
check checkpoint_is_the_first_one_step_$K test "${step_ck:-x}" = "$K"
if [[ -e "$CK.tmp" ]]; then
  # Allowed to exist; it holds the interrupted step-2K write and must never be used.
  echo "  $CK.tmp exists (step $(ckpt_step "$CK.tmp" || echo unreadable)): ignored"
fi
sum_before=$(md5sum <"$CK")

# ---- (c) restart from it on 1 rank, to the same step N ----------------------------------------
t0=$SECONDS
check restart_after_kill run restart.log 1 -checkpoint_restart "$CK" -output_dir restart \
  -checkpoint_file restart/final.h5 -checkpoint_at_end true -output_final_dump restart/restart.txt
echo "  restart from step $K on 1 rank: $((SECONDS - t0)) s"
check restart_did_not_touch_checkpoint test "$(md5sum <"$CK")" = "$sum_before"
check restart_ran_from_step_$K grep -q "^done: $((N - K)) steps" restart.log

# ---- (d) the same final state as the uninterrupted run ----------------------------------------
check restart_dump_equals_reference cmp ref/ref.txt restart/restart.txt
check restart_state_bitwise_equal "$PY" "$TOOL" compare ref/final.h5 restart/final.h5 $IGNORE

# ---- SIGTERM: checkpoint, exit 0, exact restart -----------------------------------------------
mkdir -p term
CT=term/checkpoint.h5
setsid "$MPIRUN" -np 2 --oversubscribe "$BIN" "${SCENE[@]}" -output_dir term -checkpoint_file "$CT" \
  -checkpoint_at_end false -output_progress_every 1000 -output_progress_seconds 0 >term.log 2>&1 &
MPI_PID=$!
# Signal the ranks (as a batch system does) once the run is under way: progress line of step 3000.
if wait_for 120 progress_reached term.log 3000; then
  RANKS=$(echo $(pgrep -P $MPI_PID))
  echo "  SIGTERM to ranks $RANKS"
  kill -TERM $RANKS
fi
wait $MPI_PID
rc_term=$?
check sigterm_run_exits_0 test $rc_term = 0
check sigterm_message grep -q "termination signal at step [0-9]*: writing checkpoint $CT and stopping" term.log
step_term=$(ckpt_step "$CT")
echo "  SIGTERM run: rc $rc_term, checkpoint at step ${step_term:-none}"
check sigterm_checkpoint_written bash -c "[[ -n '$step_term' && '$step_term' -ge 3000 && '$step_term' -lt $N ]]"
check sigterm_no_tmp_left test ! -e "$CT.tmp"
if [[ $rc_term -ne 0 ]]; then log_tail term.log; fi

check restart_after_sigterm run restart_term.log 1 -checkpoint_restart "$CT" -output_dir restart_term \
  -checkpoint_file restart_term/final.h5 -checkpoint_at_end true -output_final_dump restart_term/restart.txt
check sigterm_restart_dump_equals_reference cmp ref/ref.txt restart_term/restart.txt
check sigterm_restart_state_bitwise_equal "$PY" "$TOOL" compare ref/final.h5 restart_term/final.h5 $IGNORE

# ---- a checkpoint of format 4 (the rank-dependent attributes at the root) is still read --------
check format4_copy "$PY" -c "import h5py, shutil, sys
shutil.copy(sys.argv[1], sys.argv[2])
with h5py.File(sys.argv[2], 'r+') as f:
    for k, v in f['rank_dependent'].attrs.items():
        if k != 'ranks':
            f.attrs[k] = v
    del f['rank_dependent']
    f.attrs['format_version'] = 4" "$CT" term/format4.h5
check restart_from_format4 run restart_v4.log 1 -checkpoint_restart term/format4.h5 -output_dir restart_v4 \
  -checkpoint_file restart_v4/final.h5 -checkpoint_at_end true -output_final_dump restart_v4/restart.txt
check format4_restart_dump_equals_reference cmp ref/ref.txt restart_v4/restart.txt

# ---- SIGTERM to one rank only: the stop decision is collective ---------------------------------
mkdir -p term1
C1=term1/checkpoint.h5
setsid "$MPIRUN" -np 2 --oversubscribe "$BIN" "${SCENE[@]}" -output_dir term1 -checkpoint_file "$C1" \
  -checkpoint_at_end false -output_progress_every 1000 -output_progress_seconds 0 >term1.log 2>&1 &
MPI_PID=$!
if wait_for 120 progress_reached term1.log 3000; then
  ONE=$(pgrep -P $MPI_PID | tail -n 1)
  echo "  SIGTERM to rank pid $ONE only"
  kill -TERM $ONE
fi
wait $MPI_PID
rc_one=$?
step_one=$(ckpt_step "$C1")
echo "  one-rank SIGTERM run: rc $rc_one, checkpoint at step ${step_one:-none}"
check sigterm_one_rank_exits_0 test $rc_one = 0
check sigterm_one_rank_checkpoint bash -c "[[ -n '$step_one' && '$step_one' -ge 3000 && '$step_one' -lt $N ]]"
if [[ $rc_one -ne 0 ]]; then log_tail term1.log; fi

# ---- SIGTERM again and again (Slurm may signal more than once): the same clean stop ------------
# Every 10 ms until the job ends, to the ranks: before the fix a later SIGTERM found SIG_DFL (the
# handler lost its flags in METIS, or PETSc reset it in PetscFinalize) and the job exited 143,
# often with no checkpoint.
mkdir -p term_burst
CB=term_burst/checkpoint.h5
setsid "$MPIRUN" -np 2 --oversubscribe "$BIN" "${SCENE[@]}" -output_dir term_burst -checkpoint_file "$CB" \
  -checkpoint_at_end false -output_progress_every 1000 -output_progress_seconds 0 >term_burst.log 2>&1 &
MPI_PID=$!
sent=0
if wait_for 120 progress_reached term_burst.log 3000; then
  RANKS=$(echo $(pgrep -P $MPI_PID))
  while kill -TERM $RANKS 2>/dev/null && [[ $sent -lt 3000 ]]; do
    sent=$((sent + 1))
    sleep 0.01
  done
fi
wait $MPI_PID
rc_burst=$?
step_burst=$(ckpt_step "$CB")
echo "  SIGTERM burst: $sent signals to ranks, rc $rc_burst, checkpoint at step ${step_burst:-none}"
check sigterm_burst_exits_0 test $rc_burst = 0
check sigterm_burst_several_signals test $sent -ge 2
check sigterm_burst_checkpoint bash -c "[[ -n '$step_burst' && '$step_burst' -ge 3000 && '$step_burst' -lt $N ]]"
check sigterm_burst_restart run restart_burst.log 1 -checkpoint_restart "$CB" -output_dir restart_burst \
  -checkpoint_file restart_burst/final.h5 -checkpoint_at_end true -output_final_dump restart_burst/restart.txt
check sigterm_burst_restart_dump_equals_reference cmp ref/ref.txt restart_burst/restart.txt
if [[ $rc_burst -ne 0 ]]; then log_tail term_burst.log; fi

# ---- (e) resuming a run that had already reached its end (a chain whose kill came too late) ----
# Twice from the reference's final checkpoint, in a copy of its folder: no step runs, and the
# series stays the uninterrupted one row for row (no copy of the last row per resume).
rm -rf resumed && mkdir -p resumed && cp ref/series.csv ref/series.h5 resumed/
for k in 1 2; do
  check resume_finished_run_$k run resumed_$k.log 2 -checkpoint_restart ref/final.h5 -output_dir resumed \
    -checkpoint_file resumed/final.h5 -output_final_dump resumed/resumed.txt
done
check resume_finished_run_ran_no_step grep -q "^done: 0 steps" resumed_2.log
check resumed_series_csv_equals_reference cmp ref/series.csv resumed/series.csv
check resumed_series_h5_rows_equal_reference "$PY" -c "import h5py, numpy as np, sys
a, b = (h5py.File(p, 'r') for p in sys.argv[1:])
same = sorted(a) == sorted(b) and all(np.array_equal(a[k][...], b[k][...], equal_nan=True) for k in a.keys())
sys.exit(0 if same else 1)" \
  ref/series.h5 resumed/series.h5

# ---- (f) series.h5 equals series.csv row for row (it is rebuilt in blocks, issue 21) ----
# A row at every step: 3001 rows, many more than one 64-row block, the same in both files.
check series_every_step run series1.log 2 -output_dir series1 -output_series_every 1 -time_steps 3000 -checkpoint_at_end false
check series_h5_equals_csv "$PY" -c "import csv, h5py, numpy as np, sys
rows = list(csv.reader(open(sys.argv[1])))
cols, vals = rows[0], np.array(rows[1:], dtype=float)
f = h5py.File(sys.argv[2], 'r')
ok = sorted(cols) == sorted(f) and len(vals) == 3001 and all(np.array_equal(f[c][...], vals[:, k], equal_nan=True) for k, c in enumerate(cols))
sys.exit(0 if ok else 1)" series1/series.csv series1/series.h5

finish
