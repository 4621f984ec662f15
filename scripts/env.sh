# Source this file to use the workspace from a shell:  . scripts/env.sh
# It activates the virtual environment (.venv) and the colcon workspace (install/),
# and sets the ROS 2 defaults this project runs with.
_tmkit_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
if [ ! -x "$_tmkit_root/.venv/bin/python" ]; then
  echo "tmkit: no .venv in $_tmkit_root; run 'make setup' first" >&2
  return 1 2>/dev/null || exit 1
fi
case $- in *u*) _tmkit_nounset=1; set +u ;; *) _tmkit_nounset= ;; esac
# shellcheck disable=SC1091
. "$_tmkit_root/.venv/bin/activate"
[ -n "$_tmkit_nounset" ] && set -u
# The venv is the ament prefix of the ROS 2 wheels: make it the underlay.
case ":${AMENT_PREFIX_PATH:-}:" in
  *":$VIRTUAL_ENV:"*) ;;
  *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
esac
case ":${CMAKE_PREFIX_PATH:-}:" in
  *":$VIRTUAL_ENV:"*) ;;
  *) export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;;
esac
if [ -f "$_tmkit_root/install/setup.bash" ]; then
  # colcon's setup scripts read unset variables: relax `set -u` while sourcing them.
  case $- in *u*) _tmkit_nounset=1; set +u ;; *) _tmkit_nounset= ;; esac
  # shellcheck disable=SC1091
  . "$_tmkit_root/install/setup.bash"
  [ -n "$_tmkit_nounset" ] && set -u
  unset _tmkit_nounset
fi
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# Discovery stays on this host unless the user opens it (see README, "Networking").
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export MESA_SHADER_CACHE_DISABLE=true
export TMKIT_ROOT="$_tmkit_root"
unset _tmkit_root
