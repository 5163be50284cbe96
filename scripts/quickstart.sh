#!/usr/bin/env bash
# One entry point for the README's Quick start and for CI.
#   scripts/quickstart.sh demo   install what is missing, build (Release), run the demo on 2 ranks
#                                (scripts/demo_box.sh: a reduced glued box under the train load)
#   scripts/quickstart.sh test   install what is missing, build (Release), run the whole ctest suite
case "${1:-}" in -h | --help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;; esac  # the header above
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-demo}"

# Debian 12 packages; installed only when missing (root: apt-get directly, otherwise sudo).
pkgs=(build-essential cmake pkg-config openmpi-bin libopenmpi-dev petsc-dev libhdf5-openmpi-dev
      libmetis-dev libeigen3-dev libgtest-dev libqhull-dev python3 python3-numpy python3-h5py python3-matplotlib python3-scipy)
# The test suite also starts a one-node Slurm cluster (mpi_tests/regression/test_slurm.sh) and reads
# the snapshots with ParaView's XDMF reader under a virtual display (test_paraview.sh).
if [ "$mode" = test ]; then pkgs+=(slurmctld slurmd slurm-client munge paraview python3-paraview xvfb xauth); fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Open MPI refuses root and more ranks than cores unless told; CI runs as root on 2 cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none

build=build
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release > "$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)"

case "$mode" in
  demo)
    BUILD=$build bash scripts/demo_box.sh out
    ;;
  test)
    cd "$build"
    ctest --output-on-failure -j "$(nproc)"
    ;;
  *)
    echo "usage: $0 demo|test" >&2
    exit 2
    ;;
esac
