#!/usr/bin/env bash
# Configures and builds the bench in build/ with Ninja (warnings are errors). Used by main.sh
# (which builds only the hil command: `scripts/build.sh hil`) and test.sh (everything).
#   scripts/build.sh [TARGET...]   only these targets (default: all)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
if [ -f build/CMakeCache.txt ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' build/CMakeCache.txt; then
  rm -rf build  # configured with another generator: start clean
fi
# RelWithDebInfo's -O2 without its -g: debug info is 37 % of the build's time (hil_engine and
# what it needs from scratch, 273 s with -g and 200 s without, on this project's 2-core machine,
# session 6), and CI has 20 minutes. For a debugger, configure build/ yourself with the default.
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHIL_STRICT=ON \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -DNDEBUG"
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build build -j "$(nproc)" "${targets[@]}"
