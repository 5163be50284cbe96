#!/usr/bin/env bash
# Benchmark scenes S1 (dilute) and S2 (dense) of ../shared/bench/BENCH.md: ballastdem and the peers
# (LIGGGHTS, LAMMPS; Debian packages `liggghts lammps`) in the same run of the machine, interleaved,
# repetitions alternating the order. Writes the same CSV as ../shared/bench/run_peers.sh, so
# ../shared/bench/tools.py summarizes it, plus the physics check of the final states.
#
#   scripts/bench_compare.sh [REPS]          (default 2)
# Environment: CODES="ballastdem ballastdem_notrack liggghts lammps" NPS="1 2" SCENES="S1 S2"
#              OUT=docs/bench/<date>   (results folder)   BUILD=build
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
REPS=${1:-2}
CODES=${CODES:-"ballastdem ballastdem_notrack liggghts lammps"}
NPS=${NPS:-"1 2"}
SCENES=${SCENES:-"S1 S2"}
BUILD=${BUILD:-build}
OUT=${OUT:-docs/bench/$(date -u +%Y%m%d)}
bench=$root/../shared/bench
work=$(mktemp -d -p "${TMPDIR:-/tmp}")  # scratch: peers need their inputs beside them
mkdir -p "$OUT/logs"
OUT=$(cd "$OUT" && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
MPIRUN=(mpirun --allow-run-as-root --oversubscribe)

cp "$bench"/*.py "$bench"/in.*.bench "$bench"/particles_S*.txt "$work"/
( cd "$work" && python3 gen_particles.py --txt2data particles_S1.txt data_S1.lmp > /dev/null &&
  python3 gen_particles.py --txt2data particles_S2.txt data_S2.lmp > /dev/null )
CSV=$OUT/runs.csv
echo "scene,code,np,rep,N,steps,wall_s,loop_s,maxrss_kb,load1_before,load1_after,nproc,date,user_s,sys_s,other_cpu_s,steal_s" > "$CSV"
{
  echo "# commit $(git rev-parse --short HEAD) $(git log -1 --format=%cs)"
  dpkg-query -W -f='${Package} ${Version}\n' liggghts lammps openmpi-bin 2>/dev/null || true  # a peer not installed: listed as missing
  echo "# host: $(nproc) cores, $(awk '/MemTotal/{printf "%.1f GiB", $2/1048576}' /proc/meminfo), $(. /etc/os-release; echo "$PRETTY_NAME")"
  echo "# cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
} > "$OUT/versions.txt"
cat "$OUT/versions.txt"

cpustat() { awk '/^cpu /{print $2+$3+$4+$7+$8, $9}' /proc/stat; }
HZ=$(getconf CLK_TCK)
rev() { local out=""; for w in $1; do out="$w $out"; done; echo $out; }

for rep in $(seq 1 "$REPS"); do
  codes=$CODES; nps=$NPS
  if [ $((rep % 2)) -eq 0 ]; then codes=$(rev "$CODES"); nps=$(rev "$NPS"); fi
  for scene in $SCENES; do
    steps=40000; [ "$scene" = S2 ] && steps=10000
    lower=$(echo "$scene" | tr 'S' 's')
    opts=$root/inputs/bench/${lower}_settle.opts; [ "$scene" = S2 ] && opts=$root/inputs/bench/s2_dense.opts
    for code in $codes; do
      for np in $nps; do
        tag="${scene}_${code}_np${np}_r${rep}"
        log=$OUT/logs/log.$tag
        dump=$work/$tag.dump
        l0=$(cut -d' ' -f1 /proc/loadavg)
        read -r b0 s0 < <(cpustat)
        case "$code" in
          ballastdem|ballastdem_notrack)
            track=true; [ "$code" = ballastdem_notrack ] && track=false
            ( cd "$root" && /usr/bin/time -v -o "$OUT/logs/time.$tag" "${MPIRUN[@]}" -np "$np" "$BUILD/ballast_dem" \
                -options_file "$opts" -energy_track "$track" -output_dir "$work/out_$tag" -output_final_dump "$dump" \
                -log_view ":$OUT/logs/logview.$tag.txt" > "$log" 2>&1 ) ;;
          liggghts|lammps)
            exe=liggghts; inp=in.liggghts.bench
            [ "$code" = lammps ] && { exe=lmp; inp=in.lammps.bench; }
            ( cd "$work" && /usr/bin/time -v -o "$OUT/logs/time.$tag" "${MPIRUN[@]}" -np "$np" "$exe" -in "$inp" -log "$log" \
                -screen none -var DATA "data_${scene}.lmp" -var NSTEPS "$steps" -var THERMO 5000 -var OUT "$dump" ) ;;
        esac
        read -r b1 s1 < <(cpustat)
        l1=$(cut -d' ' -f1 /proc/loadavg)
        T=$OUT/logs/time.$tag
        wall=$(awk -F': ' '/Elapsed \(wall clock\)/{n=split($2,a,":"); s=0; for(i=1;i<=n;i++) s=s*60+a[i]; print s}' "$T")
        rss=$(awk -F': ' '/Maximum resident set size/{print $2}' "$T")
        usr=$(awk -F': ' '/User time/{print $2}' "$T")
        sys=$(awk -F': ' '/System time/{print $2}' "$T")
        case "$code" in
          ballastdem*) loop=$(awk '/^done:/{print $5}' "$log" | tail -1); natoms=66960 ;;
          *) loop=$(awk '/^Loop time of/{print $4}' "$log" | tail -1)
             natoms=$(awk '/^Loop time of/{for(i=1;i<=NF;i++) if($i=="with") print $(i+1)}' "$log" | tail -1) ;;
        esac
        other=$(awk -v b0="$b0" -v b1="$b1" -v hz="$HZ" -v u="$usr" -v s="$sys" 'BEGIN{printf "%.1f", (b1-b0)/hz-u-s}')
        steal=$(awk -v a="$s0" -v b="$s1" -v hz="$HZ" 'BEGIN{printf "%.1f", (b-a)/hz}')
        echo "$scene,$code,$np,$rep,$natoms,$steps,$wall,$loop,$rss,$l0,$l1,$(nproc),$(date -u +%FT%TZ),$usr,$sys,$other,$steal" >> "$CSV"
        printf '%-32s wall %8.2f s  loop %8.2f s  load %s -> %s  other-cpu %s s\n' "$tag" "$wall" "$loop" "$l0" "$l1" "$other"
        [ "$rep" -gt 1 ] && rm -f "$dump"
      done
    done
  done
done

{ echo "# all runs"; python3 "$work/tools.py" summarize "$CSV"; echo
  echo "# runs not disturbed by other processes (their CPU time <= 5% of the wall time)"
  python3 "$work/tools.py" summarize "$CSV" 0.05; echo
  echo "# physics check (final states of repetition 1, tools.py metrics)"
  for scene in $SCENES; do
    ls "$work"/${scene}_*_r1.dump > /dev/null 2>&1 && python3 "$work/tools.py" metrics "$work"/${scene}_*_r1.dump
  done; } | tee "$OUT/summary.txt"
rm -rf "$work"
