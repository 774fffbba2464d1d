#!/usr/bin/env bash
# Configures and builds the bench in build/ with Ninja (warnings are errors). Used by main.sh
# (which builds only the hil command: `scripts/build.sh hil`) and test.sh (everything).
#   scripts/build.sh [TARGET...]   only these targets (default: all)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
if [ -f build/CMakeCache.txt ] && { ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' build/CMakeCache.txt ||
  ! grep -q '^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++-14$' build/CMakeCache.txt; }; then
  rm -rf build  # configured with another generator or compiler: start clean
fi
# RelWithDebInfo's -O2 without its -g: debug info is 37 % of the build's time (hil_engine and
# what it needs from scratch, 273 s with -g and 200 s without, on this project's 2-core machine,
# session 6), and CI has 20 minutes. For a debugger, configure build/ yourself with the default.
# Clang 14 (Debian 12's), not GCC 12: it compiles this tree 1.29x faster (10 of its files picked
# at random, 75.2 s with g++ and 58.3 s with clang++ at -O2, session 8), and the sanitizer and
# fuzz builds need it anyway.
cmake -S . -B build -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DHIL_STRICT=ON "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -DNDEBUG"
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build build -j "$(nproc)" "${targets[@]}"
