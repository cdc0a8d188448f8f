#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds Tactus and runs the built-in demo with simulated
# devices: a window when a display exists (until you close it or press Ctrl-C), else 10 s headless.
# The last frame and a JSON report land in ./out. Extra arguments go to `tactus run`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j "$(nproc)" --target tactus
args=(run --sim --out out)
if [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ]; then
  args+=(--headless)
  # 10 s unless the caller gave a duration of their own.
  case " $* " in *" --duration "*|*" --duration="*) ;; *) args+=(--duration 10) ;; esac
fi
exec ./build/runtime/tactus "${args[@]}" "$@"
