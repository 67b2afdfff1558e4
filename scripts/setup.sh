#!/usr/bin/env bash
# Installs what is missing and builds the workspace; quick when nothing is missing.
#   1. Debian packages (scripts/debian-packages.txt), as root;
#   2. .venv from /usr/bin/python3 --system-site-packages with requirements.txt (exact pins);
#   3. catkin_make in Release with /usr/bin/python3.
# Options: --bench (also requirements-bench.txt), --rviz (also
# scripts/debian-packages-rviz.txt: RViz and a virtual X server, for `make rviz-shot`),
# --deps (steps 1 and 2 only: the Dockerfile installs them before it copies the sources, so
# that a source edit keeps them).
set -euo pipefail
bench=0 deps_only=0
lists=(scripts/debian-packages.txt)
for arg in "$@"; do
  case "$arg" in
    --bench) bench=1 ;;
    --rviz) lists+=(scripts/debian-packages-rviz.txt) ;;
    --deps) deps_only=1 ;;
    *) echo "[setup] error: unknown option $arg (known: --bench, --rviz, --deps)" >&2; exit 2 ;;
  esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
mkdir -p .stamps

log() { printf '[setup] %s\n' "$*"; }

# 1. Debian packages
mapfile -t pkgs < <(cat "${lists[@]}" | grep -vE '^\s*(#|$)')
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  log "installing ${#missing[@]} Debian packages: ${missing[*]}"
  if [ "$(id -u)" != 0 ]; then
    echo "[setup] error: these Debian packages are missing and installing them needs root: ${missing[*]}" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# 2. the venv (with --bench also the benchmarks' extra packages); one stamp per file
reqs=(requirements.txt)
((bench)) && reqs+=(requirements-bench.txt)
[ -x .venv/bin/python ] || {
  log "creating .venv"
  /usr/bin/python3 -m venv --system-site-packages .venv
  rm -f .stamps/venv-*
}
for r in "${reqs[@]}"; do
  h=$(sha256sum "$r" | cut -c1-16)
  [ "$(cat ".stamps/venv-$r" 2>/dev/null)" = "$h" ] && continue
  log "installing the PyPI packages of $r"
  .venv/bin/pip install -q --disable-pip-version-check -r "$r" > .stamps/pip.log 2>&1 || {
    grep -v "^WARNING: Location" .stamps/pip.log | tail -n 20 >&2
    echo "[setup] error: pip could not install $r (log: .stamps/pip.log)" >&2
    exit 1
  }
  echo "$h" > ".stamps/venv-$r"
done
.venv/bin/python -c "import pybullet, numpy, scipy, pytest, ompl, numba" > /dev/null 2>&1 || {
  echo "[setup] error: the venv lacks packages" >&2
  exit 1
}

if ((deps_only)); then
  log "Debian packages and venv ready"
  exit 0
fi

# message files are globbed when cmake configures: a new or removed one needs a new
# configure, which --force-cmake does
files_hash=$(find src -path '*/msg/*.msg' -o -path '*/srv/*.srv' -o -path '*/action/*.action' \
  -o -name CMakeLists.txt -o -name package.xml | sort | sha256sum | cut -c1-16)
force=()
[ "$(cat .stamps/catkin_files 2>/dev/null)" = "$files_hash" ] || force=(--force-cmake)
log "catkin_make (Release)${force:+ ${force[*]}}"
PATH=/usr/bin:$PATH catkin_make "${force[@]}" -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=OFF > .stamps/catkin_make.log 2>&1 || {
  tail -n 60 .stamps/catkin_make.log >&2
  echo "[setup] error: catkin_make failed; full log in .stamps/catkin_make.log" >&2
  exit 1
}
echo "$files_hash" > .stamps/catkin_files
# the motion node's compiled collision kernels: numba's cache (__pycache__ beside the
# source) is filled here, so that no node compiles them at its first start
kernels=src/euroc_motion/src/euroc_motion/collision_kernels.py
k_hash=$( (sha256sum "$kernels"; .venv/bin/pip freeze 2>/dev/null | grep -i '^numba==') \
  | sha256sum | cut -c1-16)
if [ "$(cat .stamps/kernels 2>/dev/null)" != "$k_hash" ] \
  || ! ls src/euroc_motion/src/euroc_motion/__pycache__/collision_kernels.*.nbi > /dev/null 2>&1; then
  log "compiling the motion node's collision kernels (numba's cache)"
  PYTHONPATH=src/euroc_motion/src .venv/bin/python -c \
    "from euroc_motion import collision_kernels as k; print(f'[setup] kernels in {k.warm_up():.1f} s')" || {
    echo "[setup] error: the collision kernels do not compile" >&2
    exit 1
  }
  echo "$k_hash" > .stamps/kernels
fi
log "build ready; 'source env.sh' for a ROS shell"
