#!/usr/bin/env bash
# ThreadSanitizer over every test that runs more than one thread of the bench's own: the
# lock-free hand-overs, the shared arm model, the real-time runtime (world loop, self-clocked
# FCI arm over the libfranka stand-in, supervisor). Builds in build-tsan/ (-O1, no debug info:
# only these targets), runs them, fails on any report. Called by scripts/test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
targets=(runtime_buffers_test arm_model_threads_test engine_realtime_threads_test)
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
  -DHIL_TSAN=ON -DHIL_BUILD_BENCHMARKS=OFF > /dev/null
cmake --build build-tsan -j "$(nproc)" --target "${targets[@]}"
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1"
for t in "${targets[@]}"; do
  echo "== TSan: $t"
  "build-tsan/tests/$t" --gtest_brief=1
done
