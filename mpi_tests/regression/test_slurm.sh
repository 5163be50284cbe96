#!/usr/bin/env bash
# The slurm/ scripts on a real Slurm: a one-node cluster of this host (Debian's munged, slurmctld,
# slurmd, started here with a generated slurm.conf; state, spool, logs and the munge key in
# <work_dir>/cluster (spool and munge socket in a short /tmp folder if that path is too long for a
# Unix socket); ports picked free from 6917 up). It fails unless `scontrol ping` reports the
# controller it started as UP, the node gets IDLE and a first batch job runs. Then:
#  1. a chain of 3 jobs from slurm/chain_submit.sh (afterok): the first links stop early through
#     -checkpoint_walltime (time limit 2 min, walltime margin so that each link runs a fraction of
#     the run), the next ones restart from the checkpoint; every job must end COMPLETED with exit
#     code 0, at least one restart must happen, and the final text dump must equal that of an
#     uninterrupted run byte for byte (cmp). If the run is not complete after the 3 jobs (a slow,
#     loaded machine), chain_submit.sh is called again on the same run folder (continuation);
#     if the first link already completed the run (the machine got faster than the reference run),
#     the chain is redone with a shorter walltime. A job on the complete run does nothing;
#  2. a job-array campaign (slurm/campaign.sbatch) of 3 tiny cases: all 3 COMPLETED;
#  3. slurm/run_case.sbatch; SIGTERM to a running job's batch shell (checkpoint, COMPLETED); a small
#     strong+weak scaling study (slurm/scaling_submit.sh);
#  4. the fallback without Slurm (campaign.sbatch and chain_submit.sh --local with plain mpirun).
# Job states come from `scontrol show job` (MinJobAge keeps the records; sacct needs slurmdbd,
# which is not set up) and, as a fallback, from the jobcomp/filetxt log. The daemons are stopped
# on exit (trap); nothing else is killed.
# Needs root and the Debian 12 packages slurmctld slurmd slurm-client munge
# (apt-get install --no-install-recommends slurmctld slurmd slurm-client munge); without them it
# prints a FAIL line naming them and exits 1. Docs: docs/slurm.md.
#
#   bash test_slurm.sh <path/to/ballast_dem> [work_dir]
set -u

. "$(dirname "$0")/common.sh"
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
SL=$REPO/slurm
PATH=$PATH:/usr/sbin:/sbin
T_START=$SECONDS

finish() {
  stop_cluster
  echo "total time: $((SECONDS - T_START)) s"
  echo "$PASS passed, $FAIL failed"
  [[ $FAIL -eq 0 ]]
  exit
}
wait_for() {  # wait_for <seconds> <command...>: poll every 0.2 s until the command succeeds
  local deadline=$((SECONDS + $1))
  shift
  while ! "$@"; do
    [[ $SECONDS -ge $deadline ]] && return 1
    sleep 0.2
  done
}

# ---- prerequisites ---------------------------------------------------------------------------
PKGS="slurmctld slurmd slurm-client munge"
missing=()
for c in munged munge unmunge slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  command -v "$c" >/dev/null 2>&1 || missing+=("$c")
done
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "FAIL slurm_installed: missing ${missing[*]}; install the Debian 12 packages:"
  echo "     apt-get install --no-install-recommends $PKGS"
  echo "0 passed, 1 failed"
  exit 1
fi
if [[ $(id -u) -ne 0 ]]; then
  echo "FAIL slurm_needs_root: the test cluster runs slurmd/slurmctld as root (SlurmUser=root)"
  echo "0 passed, 1 failed"
  exit 1
fi
check slurm_installed true

# A clean environment: no outer Slurm job, no BALLAST_* settings of the caller.
for v in $(compgen -v SLURM_) $(compgen -v BALLAST_); do unset "$v"; done
export BALLAST_DEM=$BIN BALLAST_MPIRUN=$MPIRUN

# ---- the cluster -----------------------------------------------------------------------------
CL=$WORK/cluster
NODE=$(hostname -s)
CLUSTER=ballast$$
MUNGED_PID="" CTLD_PID="" SLURMD_PID=""

# Daemons of an earlier run of this script that was killed before its trap ran: only processes
# whose command line names this work folder's cluster files.
for pf in "$CL"/run/*.pid; do
  [[ -f $pf ]] || continue
  p=$(cat "$pf" 2>/dev/null)
  if [[ -n $p ]] && tr '\0' ' ' <"/proc/$p/cmdline" 2>/dev/null | grep -qF "$CL/"; then
    echo "  stopping daemon pid $p left by an earlier run ($(basename "$pf"))"
    kill -TERM "$p" 2>/dev/null
    wait_for 10 bash -c "! kill -0 $p 2>/dev/null" || kill -KILL "$p" 2>/dev/null
  fi
done
(cd "$WORK" && rm -rf cluster ref chain_* campaign run_case scaling nosl_* scene.opts case_*.opts ./*.log)
mkdir -p "$CL"/{state,spool,log,run,key,sock}
chmod 700 "$CL/key"
chmod 755 "$CL/sock" "$CL"
# Unix socket paths must fit in sun_path (108 bytes): slurmstepd creates <spool>/<node>_<job>.<step>
# and munged <sockdir>/munge.sock; munged also wants every folder above its socket searchable by
# all. If the work folder is too deep or not searchable, spool and socket go to a short folder of
# their own in /tmp (removed at the end).
SPOOL=$CL/spool
SOCKDIR=$CL/sock
SHORT=""
searchable() {  # every folder from $1 up is searchable (x) by others
  local d=$1
  while [[ $d != / ]]; do
    [[ $(($(stat -c %a "$d") % 10 & 1)) -eq 1 ]] || return 1
    d=$(dirname "$d")
  done
}
if [[ $((${#SPOOL} + ${#NODE} + 24)) -gt 100 || ${#SOCKDIR} -gt 90 ]] || ! searchable "$SOCKDIR"; then
  SHORT=$(mktemp -d /tmp/ballast-slurm.XXXXXX)
  chmod 755 "$SHORT"
  mkdir -p "$SHORT/spool" "$SHORT/sock"
  chmod 755 "$SHORT/sock"
  SPOOL=$SHORT/spool
  SOCKDIR=$SHORT/sock
  echo "  spool and munge socket in $SHORT (work folder path too long or not searchable)"
fi
SOCK=$SOCKDIR/munge.sock

port_in_use() {  # port_in_use <port>: a TCP socket (v4 or v6) is bound to it
  local hex
  hex=$(printf '%04X' "$1")
  awk -v p="$hex" 'FNR > 1 { n = split($2, a, ":"); if (a[n] == p) f = 1 } END { exit !f }' /proc/net/tcp /proc/net/tcp6 2>/dev/null
}
CTLD_PORT=""
for ((p = 6917; p < 7017; p += 2)); do
  if ! port_in_use $p && ! port_in_use $((p + 1)); then CTLD_PORT=$p; break; fi
done
if [[ -z $CTLD_PORT ]]; then echo "FAIL free_ports: no free pair of ports in 6917-7017"; FAIL=$((FAIL + 1)); finish; fi
SLURMD_PORT=$((CTLD_PORT + 1))
MEM=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
CPUS=$(nproc)

export SLURM_CONF=$CL/slurm.conf
cat >"$SLURM_CONF" <<EOF
# One-node test cluster of test_slurm.sh (generated; everything under $CL).
ClusterName=$CLUSTER
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCK
StateSaveLocation=$CL/state
SlurmdSpoolDir=$SPOOL
SlurmctldPidFile=$CL/run/slurmctld.pid
SlurmdPidFile=$CL/run/slurmd.pid
SlurmctldLogFile=$CL/log/slurmctld.log
SlurmdLogFile=$CL/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$CL/log/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
MinJobAge=3600
KillWait=10
SlurmdParameters=config_overrides
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=test Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF

stop_cluster() {  # scancel our jobs, then stop the daemons this script started (idempotent)
  [[ -z $MUNGED_PID$CTLD_PID$SLURMD_PID ]] && return 0
  trap - EXIT INT TERM
  local p left=""
  if [[ -n $CTLD_PID ]] && kill -0 "$CTLD_PID" 2>/dev/null; then
    local jobs
    jobs=$(timeout 10 squeue -h -o %A 2>/dev/null)
    if [[ -n $jobs ]]; then
      echo "  cancelling jobs left: $(echo $jobs)"
      # shellcheck disable=SC2086
      timeout 10 scancel $jobs 2>/dev/null
      wait_for 30 bash -c '[[ -z $(timeout 5 squeue -h -o %A 2>/dev/null) ]]'
    fi
  fi
  for p in $SLURMD_PID $CTLD_PID; do kill -TERM "$p" 2>/dev/null; done
  for p in $SLURMD_PID $CTLD_PID; do
    wait_for 20 bash -c "! kill -0 $p 2>/dev/null" || kill -KILL "$p" 2>/dev/null
  done
  if [[ -n $MUNGED_PID ]]; then
    kill -TERM "$MUNGED_PID" 2>/dev/null
    wait_for 10 bash -c "! kill -0 $MUNGED_PID 2>/dev/null" || kill -KILL "$MUNGED_PID" 2>/dev/null
  fi
  wait $SLURMD_PID $CTLD_PID $MUNGED_PID 2>/dev/null
  for p in $SLURMD_PID $CTLD_PID $MUNGED_PID; do kill -0 "$p" 2>/dev/null && left+=" $p"; done
  # Any process still naming the cluster files (none expected).
  left+=$(pgrep -f "$CL/slurm.conf|$SOCK" 2>/dev/null | tr '\n' ' ')
  if [[ -n ${left// /} ]]; then
    echo "FAIL daemons_stopped: still running:$left"
    FAIL=$((FAIL + 1))
  else
    echo "PASS daemons_stopped"
    PASS=$((PASS + 1))
  fi
  MUNGED_PID="" CTLD_PID="" SLURMD_PID=""
  [[ -n $SHORT ]] && rm -rf "$SHORT"
}
trap 'stop_cluster' EXIT
trap 'echo "interrupted"; exit 1' INT TERM

cd "$WORK"
echo "ballast_dem: $BIN"
echo "work folder: $WORK"
echo "cluster $CLUSTER: node $NODE, $CPUS CPUs, RealMemory $MEM MB, ports $CTLD_PORT/$SLURMD_PORT, SLURM_CONF=$SLURM_CONF"

dd if=/dev/urandom of="$CL/key/munge.key" bs=1024 count=1 status=none
chmod 400 "$CL/key/munge.key"
munged -F --key-file="$CL/key/munge.key" --socket="$SOCK" --pid-file="$CL/run/munged.pid" \
  --log-file="$CL/log/munged.log" --seed-file="$CL/key/munged.seed" >"$CL/log/munged.out" 2>&1 &
MUNGED_PID=$!
munge_ok() { munge -S "$SOCK" -n 2>/dev/null | unmunge -S "$SOCK" >/dev/null 2>&1; }
check munged_started wait_for 20 munge_ok
if ! munge_ok; then tail -n 5 "$CL/log/munged.log" "$CL/log/munged.out" 2>/dev/null; finish; fi

slurmctld -D -f "$SLURM_CONF" >"$CL/log/slurmctld.out" 2>&1 &
CTLD_PID=$!
slurmd -D -f "$SLURM_CONF" >"$CL/log/slurmd.out" 2>&1 &
SLURMD_PID=$!
ping_up() { timeout 10 scontrol ping 2>/dev/null | grep -q "Slurmctld(primary) at $NODE is UP"; }
ours() {  # the controller that answers is the one started here: our cluster name and port
  local c
  c=$(timeout 10 scontrol show config 2>/dev/null)
  grep -Eq "^ClusterName *= *$CLUSTER\$" <<<"$c" && grep -Eq "^SlurmctldPort *= *$CTLD_PORT\$" <<<"$c" \
    && kill -0 "$CTLD_PID" 2>/dev/null
}
node_idle() { [[ $(timeout 10 sinfo -h -n "$NODE" -o %T 2>/dev/null) == idle ]]; }
check scontrol_ping_up wait_for 60 ping_up
echo "  $(timeout 10 scontrol ping 2>&1)"
check controller_is_ours ours
check node_idle wait_for 60 node_idle
echo "  node: $(timeout 10 sinfo -h -n "$NODE" -o '%N %T %c CPUs %m MB' 2>&1)"
if [[ $FAIL -ne 0 ]]; then
  for f in slurmctld.log slurmd.log slurmctld.out slurmd.out; do
    echo "  --- $f"
    tail -n 15 "$CL/log/$f" 2>/dev/null | sed 's/^/    /'
  done
  finish
fi

# ---- job bookkeeping -------------------------------------------------------------------------
# job_record <id>: "STATE EXITCODE" of a finished or running job (array: every task, one a line).
job_record() {
  local r
  r=$(timeout 10 scontrol show job -o "$1" 2>/dev/null | sed -nE 's/.*JobState=([A-Z_]+).* ExitCode=([0-9:]+).*/\1 \2/p')
  if [[ -z $r && -f $CL/log/jobcomp.txt ]]; then  # record purged: the completion log
    r=$(grep -E "^JobId=$1 " "$CL/log/jobcomp.txt" | sed -nE 's/.*JobState=([A-Z_]+).* ExitCode=([0-9:]+).*/\1 \2/p' | tail -n 1)
  fi
  echo "$r"
}
all_completed() {  # all_completed <id...>: every job (and array task) COMPLETED with exit code 0:0
  local id r ok=0
  for id in "$@"; do
    r=$(job_record "$id")
    echo "  job $id: ${r//$'\n'/, }"
    [[ -n $r ]] || ok=1
    while read -r st ec; do
      [[ -z $st ]] && continue
      [[ $st == COMPLETED && $ec == 0:0 ]] || ok=1
    done <<<"$r"
  done
  return $ok
}
jobs_done() { [[ -z $(timeout 10 squeue -h -j "$(IFS=,; echo "$*")" -o %i 2>/dev/null) ]]; }
wait_jobs() {  # wait_jobs <timeout_s> <id...>
  local t=$1
  shift
  wait_for "$t" jobs_done "$@"
}

# A first batch job must run (credentials, spool, slurmstepd), or nothing else will.
hid=$(timeout 20 sbatch --parsable -n 1 -t 1 -o "$WORK/hello-%j.out" --wrap 'echo "hello from job $SLURM_JOB_ID"' 2>&1)
hid=${hid%%;*}
wait_jobs 60 "$hid"
first_job_ok() { grep -qs "hello from job $hid" "$WORK/hello-$hid.out" && all_completed "$hid"; }
check first_job_runs first_job_ok
if [[ $FAIL -ne 0 ]]; then
  echo "  sbatch: $hid"
  for f in slurmd.log slurmctld.log; do
    echo "  --- $f"
    tail -n 15 "$CL/log/$f" 2>/dev/null | sed 's/^/    /'
  done
  finish
fi

# ---- reference: the uninterrupted run --------------------------------------------------------
# write_scene <steps>: the chain's scene (scene.opts).
write_scene() {
  cat >scene.opts <<EOF
# ~480 spheres rain into a box and settle (the scene of test_kill_restart.sh)
-input_generate lattice
-input_lattice 10,8,6
-input_spacing 0.0101
-input_origin 0.00505,0.00505,0.0051
-input_radius_min 0.0035
-input_radius_max 0.005
-input_jitter 0.0003
-input_seed 3
-input_velocity_noise 0.3
-box_lo 0,0,0
-box_hi 0.101,0.0808,0.1
-contact_kn 5e4
-contact_ks 3.3e4
-contact_damping_ratio 0.2
-time_gravity 0,0,-40
-time_dt 1e-5
-time_steps $1
-domain_check_every 3
-output_snapshots false
-output_series_every 1000
EOF
}
loop_s() { sed -nE 's/^done: [0-9]+ steps in ([0-9.]+) s.*/\1/p' "$1" | tail -n 1; }
reference() {  # reference <steps>: the uninterrupted run on 2 ranks -> ref/final.txt, T_REF
  write_scene "$1"
  rm -rf ref
  mkdir -p ref
  local t0=$SECONDS
  timeout 300 "$MPIRUN" -np 2 --oversubscribe "$BIN" -options_file scene.opts -output_dir ref \
    -output_final_dump ref/final.txt >ref.log 2>&1
  local rc=$?
  T_REF=$(loop_s ref.log)
  echo "  reference: 480 spheres, $1 steps on 2 ranks, time loop ${T_REF:-?} s ($((SECONDS - t0)) s in all)"
  return $rc
}
# The chain needs a run of a few seconds at least (the shortest walltime is 1 s): on a fast, idle
# machine the number of steps grows from 20,000.
N=20000
reference $N
rc_ref=$?
if [[ $rc_ref -eq 0 && -n $T_REF ]] && awk -v t="$T_REF" 'BEGIN { exit !(t < 4) }'; then
  N=$(awk -v t="$T_REF" -v n=$N 'BEGIN { f = int(4 / (t > 0.1 ? t : 0.1)) + 1; if (f > 10) f = 10; print n * f }')
  reference $N
  rc_ref=$?
fi
check reference_run test $rc_ref = 0
if [[ ! -s ref/final.txt ]]; then grep -v "Configure options" ref.log | tail -n 12; FAIL=$((FAIL + 1)); finish; fi

# ---- 1. the chain ----------------------------------------------------------------------------
LIMIT=2      # time limit of every job [min]
# The scripts' default --signal=B:TERM@120 would come at once with a 2-minute limit (and a SIGTERM
# during set-up kills a rank): jobs submitted here directly get a later one and a smaller margin.
SIG=--signal=B:TERM@10
LINKS=3      # jobs per chain_submit.sh call
CHAIN_BUDGET=240  # s for all chain attempts
chain_deadline=$((SECONDS + CHAIN_BUDGET))
walltime_for() { awk -v t="$1" -v f="$2" 'BEGIN { w = int(t / f); if (w < 1) w = 1; if (w > 30) w = 30; print w }'; }
CHAIN_IDS=()
# chain_attempt <dir> <walltime_s>: chain_submit.sh, then continuations until the run is complete.
chain_attempt() {
  local dir=$1 w=$2 margin=$((LIMIT * 60 - $2)) round=0 ids
  CHAIN_IDS=()
  while [[ ! -f $dir/chain.complete && $SECONDS -lt $chain_deadline ]]; do
    round=$((round + 1))
    echo "  $dir, round $round: chain_submit.sh -n $LINKS -t $LIMIT --margin $margin (walltime about $w s)"
    bash "$SL/chain_submit.sh" -n $LINKS -t $LIMIT --margin $margin --ntasks 2 --run-dir "$dir" --bin "$BIN" \
      scene.opts -output_final_dump "$dir/final.txt" >"$dir.submit$round.log" 2>&1
    ids=$(cat "$dir/chain.jobs" 2>/dev/null)
    if [[ -z $ids ]]; then echo "  submission failed:"; sed 's/^/    /' "$dir.submit$round.log"; return 1; fi
    # shellcheck disable=SC2206
    CHAIN_IDS+=($ids)
    rm -f "$dir/chain.jobs"
    # shellcheck disable=SC2086
    if ! wait_jobs $((chain_deadline - SECONDS > 30 ? chain_deadline - SECONDS : 30)) $ids; then
      echo "  chain jobs still queued or running at the deadline"
      return 1
    fi
    # A failed link cancels the rest; no point in continuing.
    # shellcheck disable=SC2086
    all_completed $ids >/dev/null || return 1
  done
  [[ -f $dir/chain.complete ]]
}
restarts_in() { grep -l "restarting from checkpoint" "$1"/slurm-*.out 2>/dev/null | wc -l; }
early_in() { grep -l "^wall-clock limit reached at step" "$1"/job_*.log 2>/dev/null | wc -l; }

W=$(walltime_for "${T_REF:-10}" 2.5)
CHAIN=$WORK/chain_1
mkdir -p "$CHAIN"
t0=$SECONDS
chain_attempt "$CHAIN" "$W"
if [[ -f $CHAIN/chain.complete && $(early_in "$CHAIN") -eq 0 ]]; then
  # The first link finished the whole run: faster than the reference. Again, with a third of that.
  t1=$(loop_s "$(ls "$CHAIN"/job_*.log | head -n 1)")
  W=$(walltime_for "${t1:-1}" 3)
  echo "  the first link completed the run (time loop ${t1:-?} s): again with walltime $W s"
  CHAIN=$WORK/chain_2
  mkdir -p "$CHAIN"
  chain_attempt "$CHAIN" "$W"
fi
echo "  chain: jobs ${CHAIN_IDS[*]}, $(early_in "$CHAIN") stopped by -checkpoint_walltime, $(restarts_in "$CHAIN") restarted, $((SECONDS - t0)) s"
for f in "$CHAIN"/slurm-*.out; do
  [[ -f $f ]] || continue
  echo "    $(basename "$f"): $(grep -Eo 'fresh start|restarting from checkpoint|stopped early at step [0-9]+|run complete at step [0-9]+|nothing to do|failed.*' "$f" | paste -sd ' ' -)"
done
check chain_has_${LINKS}_jobs_or_more test ${#CHAIN_IDS[@]} -ge $LINKS
check chain_jobs_completed all_completed "${CHAIN_IDS[@]}"
check chain_run_complete test -f "$CHAIN/chain.complete"
check chain_stopped_by_walltime test "$(early_in "$CHAIN")" -ge 1
check chain_restarted test "$(restarts_in "$CHAIN")" -ge 1
# The walltime came from the time limit (squeue %L ~ LIMIT min) minus the margin.
wt_ok() {
  local v
  for v in $(sed -nE 's/.*checkpoint and stop after ([0-9]+) s of time loop.*/\1/p' "$CHAIN"/slurm-*.out); do
    [[ $v -ge $((W - 10 > 1 ? W - 10 : 1)) && $v -le $W ]] || { echo "  walltime $v s, expected $W s or a little less"; return 1; }
  done
}
check chain_walltime_from_time_limit wt_ok
check chain_final_step_$N test "$(sed -n 2p "$CHAIN/final.txt" 2>/dev/null)" = "$N"
check chain_equals_uninterrupted_run cmp ref/final.txt "$CHAIN/final.txt"
# On a complete run: chain_submit.sh submits nothing, and a chain job does nothing.
bash "$SL/chain_submit.sh" -n 1 -t $LIMIT --run-dir "$CHAIN" --bin "$BIN" scene.opts >chain_again.log 2>&1
check chain_submit_on_complete_run_submits_nothing grep -q "is complete.*nothing submitted" chain_again.log
sum=$(md5sum <"$CHAIN/final.txt")
id=$(sbatch --parsable -n 2 -t $LIMIT $SIG -o "$WORK/chain_noop-%j.out" "$SL/chain_job.sbatch" "$CHAIN" scene.opts \
  -output_final_dump "$CHAIN/final.txt")
id=${id%%;*}
wait_jobs 60 "$id"
check chain_job_on_complete_run_is_noop bash -c "grep -q 'nothing to do' '$WORK/chain_noop-$id.out' && [[ \$(md5sum <'$CHAIN/final.txt') == '$sum' ]]"
check chain_noop_job_completed all_completed "$id"

# ---- 2. job-array campaign of 3 tiny cases ---------------------------------------------------
mkdir -p campaign
for c in a:6,6,6:1 b:7,6,5:2 c:5,5,8:3; do
  IFS=: read -r name lat seed <<<"$c"
  cat >"case_$name.opts" <<EOF
-input_generate lattice
-input_lattice $lat
-input_spacing 0.0101
-input_origin 0.00505,0.00505,0.0051
-input_radius_min 0.0035
-input_radius_max 0.005
-input_seed $seed
-input_velocity_noise 0.3
-box_lo 0,0,0
-box_hi 0.0707,0.0707,0.1
-contact_kn 5e4
-contact_ks 3.3e4
-contact_damping_ratio 0.2
-time_gravity 0,0,-40
-time_dt 1e-5
-time_steps 1000
-output_snapshots false
-output_series_every 500
-output_dir $WORK/campaign/not_used
EOF
done
export BALLAST_MARGIN=30
t0=$SECONDS
aid=$(sbatch --parsable --array=0-2 --ntasks=1 --time=$LIMIT $SIG --output="$WORK/campaign/slurm-%A_%a.out" \
  "$SL/campaign.sbatch" --out "$WORK/campaign" case_a.opts case_b.opts case_c.opts)
aid=${aid%%;*}
echo "  campaign: array job $aid"
check campaign_finished wait_jobs 120 "$aid"
check campaign_3_tasks test "$(job_record "$aid" | grep -c .)" = 3
check campaign_all_completed all_completed "$aid"
last_step() { tail -n 1 "$1" 2>/dev/null | cut -d, -f1; }
check campaign_outputs bash -c "for n in a b c; do [[ \$(tail -n 1 campaign/case_\$n/series.csv | cut -d, -f1) == 1000 ]] || exit 1; done"
echo "  campaign: $((SECONDS - t0)) s"

# ---- 3. run_case.sbatch and a scaling study --------------------------------------------------
t0=$SECONDS
rid=$(sbatch --parsable --ntasks=2 --time=$LIMIT $SIG --output="$WORK/run_case-%j.out" "$SL/run_case.sbatch" case_a.opts \
  -output_dir "$WORK/run_case")
rid=${rid%%;*}
wait_jobs 120 "$rid"
check run_case_completed all_completed "$rid"
check run_case_output test "$(last_step run_case/series.csv)" = 1000
# SIGTERM to the batch shell (what --signal=B:TERM@... sends): passed on to the ranks, which write a
# checkpoint and stop; the job ends COMPLETED.
# The run is far longer than the test, so that it is still running when the signal comes however
# fast or slow the host is; the signal goes out once it has reached step 1000 (or after 90 s).
tid=$(sbatch --parsable --ntasks=2 --time=$LIMIT $SIG --output="$WORK/sigterm-%j.out" "$SL/run_case.sbatch" scene.opts \
  -output_dir "$WORK/sigterm" -output_progress_every 1000 -time_steps 100000000)
tid=${tid%%;*}
wait_for 90 progress_reached "$WORK/sigterm-$tid.out" 1000
timeout 10 scancel --batch --signal=TERM "$tid"
wait_jobs 90 "$tid"
check sigterm_job_completed all_completed "$tid"
check sigterm_checkpoint_and_stop bash -c "grep -q '^termination signal at step [0-9]*: writing checkpoint' '$WORK/sigterm-$tid.out' && test -s '$WORK/sigterm/checkpoint.h5'"
bash "$SL/scaling_submit.sh" --ranks "1 2" --strong 10,8,6 --weak 6,8,6 --steps 1000 --time $LIMIT --out "$WORK/scaling" \
  --bin "$BIN" >scaling_submit.log 2>&1
sids=$(sed -n 's/^scaling jobs: //p' scaling_submit.log)
echo "  scaling: jobs $sids"
# shellcheck disable=SC2086
check scaling_finished wait_jobs 180 $sids
# shellcheck disable=SC2086
check scaling_jobs_completed all_completed $sids
check scaling_report bash -c "[[ \$(grep -c '^| \(strong\|weak\) |' scaling/scaling.md) == 4 ]]"
sed 's/^/    /' scaling/scaling.md 2>/dev/null
echo "  run_case + scaling: $((SECONDS - t0)) s"

# ---- 4. without Slurm: plain mpirun ----------------------------------------------------------
t0=$SECONDS
(unset SLURM_CONF; BALLAST_NP=2 bash "$SL/campaign.sbatch" --out "$WORK/nosl_campaign" case_a.opts case_b.opts) \
  >nosl_campaign.log 2>&1
check no_slurm_campaign bash -c "grep -q '2 of 2 cases succeeded' nosl_campaign.log && ! grep -q 'srun' nosl_campaign.log"
(unset SLURM_CONF; bash "$SL/chain_submit.sh" --local -n 2 -t 10 --ntasks 2 --run-dir "$WORK/nosl_chain" --bin "$BIN" \
  case_b.opts -output_final_dump "$WORK/nosl_chain/final.txt") >nosl_chain.log 2>&1
check no_slurm_chain bash -c "grep -q 'run complete after link 1' nosl_chain.log && [[ \$(sed -n 2p nosl_chain/final.txt) == 1000 ]]"
echo "  without Slurm: $((SECONDS - t0)) s"

finish
