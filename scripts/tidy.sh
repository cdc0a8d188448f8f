#!/usr/bin/env bash
# Runs the curated clang-tidy checks (.clang-tidy) over every library and CLI source, with the
# compile commands of a configured build (default: build/). Exits non-zero on any finding.
#   scripts/tidy.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
dir="${1:-build}"
if [ ! -f "$dir/compile_commands.json" ]; then
  echo "tidy: $dir/compile_commands.json not found (configure with -DCMAKE_EXPORT_COMPILE_COMMANDS=ON)" >&2
  exit 2
fi
mapfile -t files < <(git ls-files 'core/*.cpp' 'haptics/*.cpp' 'render/*.cpp' 'drivers/*.cpp' 'sim/*.cpp' \
                                  'runtime/*.cpp' 'physics/*.cpp' 'python/*.cpp' 'bench/*/bench.cpp' 'bench/render/scenes.cpp' | grep -v '/fuzz/')
echo "tidy: ${#files[@]} files, $(nproc) jobs"
run-clang-tidy-14 -quiet -p "$dir" -j "$(nproc)" "${files[@]/#/$PWD/}" >"$dir/tidy.log" 2>&1 || {
  grep -E '(warning|error):' "$dir/tidy.log" | sort -u >&2
  echo "tidy: findings above (full log: $dir/tidy.log)" >&2
  exit 1
}
echo "tidy: no findings"
