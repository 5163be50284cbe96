#!/usr/bin/env bash
# The house rules of docs/ARCHITECTURE.md, checked on the source tree:
#  1. layers only look down: a file of a layer includes headers of the layers it may use, never
#     one above it (no file of core, physics, shapes, util, neighbor, parallel or io includes app/);
#  2. no source file over 800 lines, and the step skeleton (src/app/simulation.cpp) at most 400.
#   bash test_layers.sh <source dir>
set -uo pipefail
src=${1:?usage: test_layers.sh <source dir>}
cd "$src"
failed=0
# layer: the layers its files may include (besides its own)
declare -A may=(
  [core]=""
  [physics]="core"
  [shapes]="core"
  [util]="core"
  [neighbor]="core physics"
  [parallel]="core util"
  [io]="core physics neighbor parallel util shapes"
  [app]="core physics neighbor parallel util shapes io"
)
for layer in "${!may[@]}"; do
  allowed=" $layer ${may[$layer]} "
  while IFS= read -r line; do
    file=${line%%:*}
    used=$(sed -E 's/.*#include "dem\/([a-z_]+)\/.*/\1/' <<<"$line")
    if [[ "$allowed" != *" $used "* ]]; then
      echo "FAIL layer: $file ($layer) includes dem/$used/ — $layer may use only:${may[$layer]:- nothing else}"
      failed=1
    fi
  done < <(grep -rnE '#include "dem/[a-z_]+/' "include/dem/$layer" "src/$layer" 2>/dev/null)
done
while IFS= read -r f; do
  n=$(wc -l < "$f")
  if [ "$n" -gt 800 ]; then echo "FAIL size: $f has $n lines (more than 800)"; failed=1; fi
done < <(find src include mpi_tests -name '*.cpp' -o -name '*.hpp' | sort)
n=$(wc -l < src/app/simulation.cpp)
if [ "$n" -gt 400 ]; then echo "FAIL size: the step skeleton src/app/simulation.cpp has $n lines (more than 400)"; failed=1; fi
if [ "$failed" = 0 ]; then echo "PASS layers look down, files within their sizes"; fi
exit "$failed"
