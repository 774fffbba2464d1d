#!/usr/bin/env bash
# ThreadSanitizer over the tests that run threads of the bench's own. Builds in build-tsan/
# (-O2, no debug info, only these targets: at -O1 the real-time test's world loop overran its
# 1 ms under TSan, measured compute p99 1.4 ms, and its verdicts changed; there was no report), runs them, fails on any report.
#   scripts/tsan.sh        the lock-free hand-overs and the shared arm model (what CI runs:
#                          they need the controllers only; about 2 minutes from scratch)
#   scripts/tsan.sh --all  also the real-time runtime (world loop, self-clocked FCI arms over the
#                          libfranka stand-in, the SenseGlove driver's worker over the SGCore
#                          stand-in, the supervisor and its report, calibrate-ft in an arm's
#                          loop): it needs the whole engine, about 7 minutes of TSan build on a
#                          2-core machine, more than CI's budget
set -euo pipefail
cd "$(dirname "$0")/.."
targets=(runtime_buffers_test arm_model_threads_test)
if [ "${1:-}" = "--all" ]; then
  targets+=(engine_realtime_threads_test engine_realtime_glove_test engine_realtime_calibration_test)
fi
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O2 -DNDEBUG" \
  -DHIL_TSAN=ON -DHIL_BUILD_BENCHMARKS=OFF > /dev/null
cmake --build build-tsan -j "$(nproc)" --target "${targets[@]}"
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1"
for t in "${targets[@]}"; do
  echo "== ThreadSanitizer: $t"
  "build-tsan/tests/$t" --gtest_brief=1
done
