# Shared by the scripts in scripts/. Source it; it sets:
#   ROBOBIM_ROOT  repository root (the catkin package)
#   ROBOBIM_WS    catkin-tools workspace (git-ignored, inside the repository)
#   ROBOBIM_PY_VENV  the project's Python venv (git-ignored, <repository>/.venv)
# and puts /usr/bin first on PATH: Debian's ROS python tools (catkin, rostest,
# roslaunch) need Debian's python3, not a pyenv/conda one earlier on PATH.
ROBOBIM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)"
ROBOBIM_WS="${ROBOBIM_WS:-$ROBOBIM_ROOT/.ws}"
ROBOBIM_COLCON_WS="${ROBOBIM_COLCON_WS:-$ROBOBIM_ROOT/.ws_colcon}"
# The project's Python virtual environment (scripts/lib/requirements.txt,
# installed by scripts/install_deps): the Python tools run with its python.
ROBOBIM_PY_VENV="${ROBOBIM_PY_VENV:-$ROBOBIM_ROOT/.venv}"
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
export ROS_PYTHON_VERSION=3
# Only the C++ and Python message generators are used; skipping the others
# saves build time on two cores.
export ROS_LANG_DISABLE="${ROS_LANG_DISABLE:-genlisp}"

robobim_log() { printf '\033[1m[%s]\033[0m %s\n' "$(basename "$0")" "$*" >&2; }
robobim_die() { printf '\033[1;31m[%s] error:\033[0m %s\n' "$(basename "$0")" "$*" >&2; exit 1; }

# Source the built workspace (catkin-tools devel space). set -u safe.
robobim_source_ws() {
  local setup="$ROBOBIM_WS/devel/setup.bash"
  [ -f "$setup" ] || robobim_die "workspace not built: run $ROBOBIM_ROOT/scripts/build first"
  set +u
  # shellcheck disable=SC1090
  source "$setup"
  set -u
  export PATH="/usr/bin:$PATH"
}

robobim_jobs() {
  if [ -n "${ROBOBIM_JOBS:-}" ]; then echo "$ROBOBIM_JOBS"; else nproc 2>/dev/null || echo 2; fi
}
