#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds Tactus and runs the built-in demo with simulated
# devices (a window when a display exists, else headless; output in ./out).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j "$(nproc)" --target tactus
exec ./build/runtime/tactus run --sim --out out "$@"
