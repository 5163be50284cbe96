#!/usr/bin/env bash
# Tools behave like tools (issue 20 items 7 and 8): every script of scripts/, postproc/ and slurm/
# that has a #! line is executable; every one of them and every executable of the build answers
# --help with exit 0 and a text, and does nothing else (no file appears anywhere in the tree).
# Before, `scripts/demo_box.sh --help` tried to remove "--help/demo_bed", bench_bonds.sh wrote
# results into docs/bench/ and the C++ tools answered "unknown argument '--help'" with exit 2.
#   bash test_tools_help.sh <source dir> <build dir>
set -u
export PYTHONDONTWRITEBYTECODE=1  # a byte-code cache is not "something written"
src=$(readlink -f "${1:?usage: test_tools_help.sh <source dir> <build dir>}")
build=$(readlink -f "${2:?usage: test_tools_help.sh <source dir> <build dir>}")
PASS=0
FAIL=0
check() {
  local name=$1
  shift
  if "$@"; then PASS=$((PASS + 1)); echo "PASS $name"; else FAIL=$((FAIL + 1)); echo "FAIL $name"; fi
}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
marker="$work/marker"
touch "$marker"
sleep 1  # file times have a resolution of a second on some file systems

answers_help() {  # answers_help <name> <command...>: exit 0 and at least two lines on stdout
  local name=$1
  shift
  (cd "$work" && timeout 60 "$@" --help >"$work/help.out" 2>"$work/help.err")
  local rc=$?
  local lines
  lines=$(grep -c . "$work/help.out")
  if [ "$rc" -ne 0 ] || [ "$lines" -lt 2 ]; then
    echo "    $name --help: exit $rc, $lines lines; stderr: $(head -c 300 "$work/help.err")"
    return 1
  fi
}

cd "$src"
for f in scripts/* postproc/* slurm/*; do
  [ -f "$f" ] || continue
  head -c 2 "$f" | grep -q '#!' || continue
  check "executable_$f" test -x "$f"
  case "$f" in
    *render_scene.py)  # a pvpython script
      if command -v pvpython >/dev/null; then check "help_$f" answers_help "$f" pvpython "$src/$f"; fi ;;
    *) check "help_$f" answers_help "$f" "$src/$f" ;;
  esac
done
for t in ballast_templates ballast_bed ballast_track ballast_partition; do
  check "help_$t" answers_help "$t" "$build/$t"
done
(cd "$work" && OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 60 "$build/ballast_dem" -help >"$work/dem.out" 2>&1)
check help_ballast_dem test $? = 0
check help_ballast_dem_lists_options grep -q -- "-time_steps" "$work/dem.out"
# Nothing written: no file of the source tree newer than the marker.
# (Where a script's --help once wrote: its own folders, docs/ and inputs/; other tests write only
# into the build folder.)
new=$(find "$src/scripts" "$src/postproc" "$src/slurm" "$src/docs" "$src/inputs" -name __pycache__ -prune -o -type f -newer "$marker" \
  -print | head -5)
if [ -n "$new" ]; then echo "    written by a --help: $new"; fi
check help_writes_nothing test -z "$new"
new=$(find "$work" -mindepth 1 -not -name marker -not -name 'help.*' -not -name dem.out | head -5)
if [ -n "$new" ]; then echo "    written by a --help into its working folder: $new"; fi
check help_writes_nothing_in_cwd test -z "$new"
echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
