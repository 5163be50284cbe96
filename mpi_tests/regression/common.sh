# Shared prologue of the regression scripts (sourced): arguments, work folder, the MPI launcher.
#   <script> <path/to/ballast_dem> [work_dir]
BIN=${1:?usage: $(basename "$0") <ballast_dem> [work_dir]}
BIN=$(readlink -f "$BIN")
WORK=${2:-}
if [[ -z "$WORK" ]]; then WORK=$(mktemp -d); fi
mkdir -p "$WORK"
WORK=$(readlink -f "$WORK")
MPIRUN=${MPIEXEC:-mpirun}
# Open MPI as root and more ranks than cores (harmless when already set by ctest).
export OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1} OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}
export OMPI_MCA_rmaps_base_oversubscribe=${OMPI_MCA_rmaps_base_oversubscribe:-1}

# PASS/FAIL bookkeeping shared by the scripts: check <name> <command...> passes if the command succeeds.
PASS=0
FAIL=0
check() {
  local name=$1
  shift
  if "$@"; then
    PASS=$((PASS + 1))
    echo "PASS $name"
  else
    FAIL=$((FAIL + 1))
    echo "FAIL $name"
  fi
}

# kill_group_when FILE TIMEOUT_S LOG command...: run the command in a process group of its own and
# SIGKILL the whole group (scripts, mpirun, ranks) once FILE exists, as a crash at a random moment
# would; gives up waiting after TIMEOUT_S or when the command ends by itself.
kill_group_when() {
  local file=$1 timeout=$2 log=$3
  shift 3
  setsid "$@" >"$log" 2>&1 &
  local pid=$! k
  for ((k = 0; k < 5 * timeout; ++k)); do
    [ -f "$file" ] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.2
  done
  kill -9 -- -"$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
}

# progress_reached LOG N: the run's progress table (docs/output.md) has a row at step N or later.
progress_reached() { awk -v n="$2" '$1 ~ /^[0-9]+$/ && NF > 3 && $1 + 0 >= n { found = 1 } END { exit !found }' "$1" 2>/dev/null; }
