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
# roscpp's XML-RPC server binds every interface whatever ROS_IP says. On loopback (the
# default) libeuroc_loopback_bind.so is preloaded and EUROC_LOOPBACK_ONLY=1 makes it turn a
# bind() to any address into one to loopback (src/euroc_common/src/loopback_bind.c); with
# another ROS_IP or ROS_HOSTNAME, neither. Sourcing twice does not add it twice.
_euroc_lib="$_euroc_root/devel/lib/libeuroc_loopback_bind.so"
_euroc_preload=""
IFS=': ' read -r -a _euroc_list <<< "${LD_PRELOAD:-}"
for _euroc_p in "${_euroc_list[@]}"; do
  [ "$_euroc_p" = "$_euroc_lib" ] || _euroc_preload="${_euroc_preload:+$_euroc_preload:}$_euroc_p"
done
case "${ROS_HOSTNAME:-$ROS_IP}" in
  127.* | ::1 | localhost) _euroc_loopback=1 ;; # ROS's own test (rosgraph.network)
  *) _euroc_loopback=0 ;;
esac
if [ "$_euroc_loopback" = 1 ] && [ -f "$_euroc_lib" ]; then
  export EUROC_LOOPBACK_ONLY=1
  export LD_PRELOAD="$_euroc_lib${_euroc_preload:+:$_euroc_preload}"
else
  unset EUROC_LOOPBACK_ONLY
  if [ -n "$_euroc_preload" ]; then export LD_PRELOAD="$_euroc_preload"; else unset LD_PRELOAD; fi
fi
unset _euroc_lib _euroc_preload _euroc_list _euroc_p _euroc_loopback
export EUROC_ROOT="$_euroc_root"
unset _euroc_root
