#!/usr/bin/env bash
# Memory per rank falls as 1/P: peak RSS of every rank (GNU time's %M around each rank), max over
# ranks, for a generated lattice of 10^6 spheres on P = 1, 2, 4 ranks, minus the peak RSS of an
# 8-sphere run at the same P (the libraries: PETSc, MPI, HDF5, METIS). Passes if
#     (rss(P) - base(P)) / (rss(1) - base(1)) <= 1.5 / P      for P = 2 and 4.
#
#   bash test_memory_scaling.sh <path/to/ballast_dem> [work_dir]
# Environment: DEM_MEM_LATTICE (sites per axis, default 100 -> 10^6 spheres), DEM_MEM_NP (default "1 2 4").
#
# The baseline scene is 8 spheres in a small box, so that it holds the libraries only. For
# information the script also measures 8 spheres in the large box of the big scene: that run holds
# the decomposition's fixed cost, which depends on the box (its block count), not on the bodies.
set -u

. "$(dirname "$0")/common.sh"
(cd "$WORK" && rm -rf big_np* tiny_np* tiny_bigbox_np*)  # only what this script writes
TIME=/usr/bin/time

L=${DEM_MEM_LATTICE:-100}
NPS=${DEM_MEM_NP:-"1 2 4"}
NBODIES=$((L * L * L))
BOX=$(awk -v l="$L" 'BEGIN { printf "%.6g", 0.011 * l }')
# Sites 0.011 m apart from 0.0055 (the defaults), radii 2.5-5 mm: no contacts; no gravity, 2 steps.
COMMON=(-input_spacing 0.011 -time_gravity 0,0,0 -time_steps 2 -output_snapshots false -checkpoint_at_end false
        -output_series_every 1000000)
BIG=(-input_generate lattice -input_lattice $L,$L,$L -box_lo 0,0,0 -box_hi $BOX,$BOX,$BOX)
TINY=(-input_generate lattice -input_lattice 2,2,2 -box_lo 0,0,0 -box_hi 0.022,0.022,0.022)
TINY_BIGBOX=(-input_generate lattice -input_lattice 2,2,2 -box_lo 0,0,0 -box_hi $BOX,$BOX,$BOX)

if [[ ! -x $TIME ]]; then
  echo "FAIL prerequisites: $TIME (GNU time) is missing"
  echo "0 passed, 1 failed"
  exit 1
fi

PASS=0
FAIL=0
pass() { PASS=$((PASS + 1)); echo "PASS $1"; }
fail() { FAIL=$((FAIL + 1)); echo "FAIL $1"; }

# measure <tag> <np> <scene args...>: sets RSS_MAX (kB, max over ranks), RSS_ALL, WALL (s);
# returns non-zero if the run failed.
measure() {
  local tag=$1 np=$2
  shift 2
  local dir="$WORK/$tag"
  mkdir -p "$dir"
  local t0 t1 rc
  t0=$(date +%s.%N)
  # One GNU time per rank; its report goes to a file of that rank.
  timeout 600 "$MPIRUN" -np "$np" --oversubscribe bash -c \
    'exec "$0" -f "rss_kb %M" -o "$1/rss.$OMPI_COMM_WORLD_RANK" "${@:2}"' "$TIME" "$dir" "$BIN" \
    "${COMMON[@]}" -output_dir "$dir/out" "$@" >"$dir/output.txt" 2>&1
  rc=$?
  t1=$(date +%s.%N)
  WALL=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
  RSS_ALL=$(cat "$dir"/rss.* 2>/dev/null | awk '/^rss_kb/ { printf "%s%d", (n++ ? " " : ""), $2 }')
  RSS_MAX=$(cat "$dir"/rss.* 2>/dev/null | awk '/^rss_kb/ { if ($2 > m) m = $2 } END { print m + 0 }')
  local nranks
  nranks=$(echo "$RSS_ALL" | wc -w)
  if [[ $rc -ne 0 || $nranks -ne $np ]]; then
    echo "  run $tag failed (rc $rc, $nranks rank reports); output:"
    grep -v "Configure options" "$dir/output.txt" | tail -n 12 | sed 's/^/    /'
    return 1
  fi
  return 0
}

echo "ballast_dem: $BIN"
echo "work folder: $WORK"
echo "scene: $NBODIES spheres (lattice $L^3, box ${BOX} m), 2 steps; baseline: 8 spheres in a 0.022 m box"

declare -A RSS BASE BASEBIG T NBPB
ok_all=1
for P in $NPS; do
  if measure big_np$P "$P" "${BIG[@]}"; then
    RSS[$P]=$RSS_MAX
    T[$P]=$WALL
    NBPB[$P]=$(sed -n 's/.*memory: \([0-9]*\) bytes per body.*/\1/p' "$WORK/big_np$P/output.txt")
    echo "  P=$P  $NBODIES spheres: rss per rank [kB] = $RSS_ALL   (wall ${WALL} s)"
    if grep -q "^done: 2 steps.* $NBODIES bodies" "$WORK/big_np$P/output.txt"; then pass "run_${NBODIES}_np$P"; else fail "run_${NBODIES}_np$P (no 'done' line with $NBODIES bodies)"; ok_all=0; fi
  else
    fail "run_${NBODIES}_np$P"
    ok_all=0
  fi
  if measure tiny_np$P "$P" "${TINY[@]}"; then
    BASE[$P]=$RSS_MAX
    echo "  P=$P  baseline (8 spheres, small box): rss per rank [kB] = $RSS_ALL   (wall ${WALL} s)"
  else
    fail "baseline_np$P"
    ok_all=0
  fi
  if measure tiny_bigbox_np$P "$P" "${TINY_BIGBOX[@]}"; then
    BASEBIG[$P]=$RSS_MAX
    echo "  P=$P  8 spheres in the ${BOX} m box (information): rss per rank [kB] = $RSS_ALL   (wall ${WALL} s)"
  else
    BASEBIG[$P]=0
  fi
done

echo
echo "peak RSS, max over ranks [MB]; net = minus the baseline at the same P; limit = 1.5/P"
printf "%4s %12s %12s %12s %10s %8s %8s %12s %14s %8s\n" P rss base net net/P=1 limit result "bigbox-8" "bytes/body*" wall_s
r1=""
for P in $NPS; do
  [[ -n "${RSS[$P]:-}" && -n "${BASE[$P]:-}" ]] || continue
  net=$((RSS[$P] - BASE[$P]))
  if [[ $P -eq 1 ]]; then r1=$net; fi
  ratio="-"
  limit="-"
  verdict="-"
  if [[ -n "$r1" && $r1 -gt 0 ]]; then
    ratio=$(awk -v a=$net -v b=$r1 'BEGIN { printf "%.3f", a / b }')
    limit=$(awk -v p=$P 'BEGIN { printf "%.3f", 1.5 / p }')
    if [[ $P -gt 1 ]]; then
      if awk -v r=$ratio -v l=$limit 'BEGIN { exit !(r <= l) }'; then verdict=ok; else verdict=TOO_HIGH; fi
    fi
  fi
  printf "%4d %12.1f %12.1f %12.1f %10s %8s %8s %12.1f %14s %8s\n" $P $(awk -v a=${RSS[$P]} 'BEGIN{print a/1024}') \
    $(awk -v a=${BASE[$P]} 'BEGIN{print a/1024}') $(awk -v a=$net 'BEGIN{print a/1024}') "$ratio" "$limit" "$verdict" \
    $(awk -v a=${BASEBIG[$P]} 'BEGIN{print a/1024}') "${NBPB[$P]:--}" "${T[$P]:--}"
  if [[ $P -gt 1 && "$verdict" != "-" ]]; then
    if [[ $verdict == ok ]]; then pass "memory_np${P}_le_1.5/P (net ratio $ratio <= $limit)"
    else fail "memory_np${P}_le_1.5/P (net ratio $ratio > $limit)"; fi
  fi
done
echo "(* 'memory: N bytes per body (max over ranks)' of the engine; bigbox-8: 8 spheres in the ${BOX} m box)"
if [[ -z "$r1" ]]; then fail "no P=1 reference"; fi

echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
