#!/usr/bin/env bash
# ruff on every Python file (cores, nodes, tests), clang-format on the C++ sources and
# ShellCheck on the shell scripts.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t nodes < <(find src -path '*/nodes/*' -type f ! -name '*.*' 2>/dev/null)
ruff check src tests "${nodes[@]}"
ruff format --check src tests "${nodes[@]}"
mapfile -t cpp < <(find src -name '*.cpp' -o -name '*.c' -o -name '*.h' -o -name '*.hpp' 2>/dev/null)
if ((${#cpp[@]})); then
  clang-format --dry-run --Werror "${cpp[@]}"
fi
shellcheck -x scripts/*.sh env.sh .ci/run
echo "lint: ok"
