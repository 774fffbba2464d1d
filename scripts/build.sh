#!/usr/bin/env bash
# Configures and builds the bench in build/ with Ninja (warnings are errors). Used by main.sh
# and test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
if [ -f build/CMakeCache.txt ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' build/CMakeCache.txt; then
  rm -rf build  # configured with another generator: start clean
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHIL_STRICT=ON
cmake --build build -j "$(nproc)"
