# shellcheck shell=bash
# Source this at the repository root after `make build`:  source env.sh
# Gives a shell in which roslaunch, rosservice, rostest and the nodes work.
_euroc_root=$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)
if [ ! -f "$_euroc_root/devel/setup.bash" ]; then
  echo "env.sh: no build yet; run 'make build' first" >&2
  # exit only when the file is run instead of sourced
  # shellcheck disable=SC2317
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
source "$_euroc_root/devel/setup.bash"
export PATH="$_euroc_root/.venv/bin:$PATH"
export ROS_PACKAGE_PATH="$_euroc_root/tests:$_euroc_root/src:${ROS_PACKAGE_PATH}"
# Loopback unless the caller says otherwise.
export ROS_MASTER_URI="${ROS_MASTER_URI:-http://127.0.0.1:11311}"
export ROS_IP="${ROS_IP:-127.0.0.1}"
export EUROC_ROOT="$_euroc_root"
unset _euroc_root
