#!/usr/bin/env bash
# ThreadSanitizer over every test binary that runs threads of the bench's own or of an emulator:
# the lock-free hand-overs and the shared arm model, the real-time runtime (world loop,
# self-clocked FCI arms over the libfranka stand-in, the SenseGlove driver's worker over the
# SGCore stand-in, the supervisor and its report, calibrate-ft in an arm's loop, two stations
# over UDP on two threads), the drivers against their threaded wire emulators (RDT, SMP, SVH),
# the FCI driver over the wire-backed libfranka stand-in against the FCI server's 1 kHz thread,
# and the UDP link endpoint. Not yet (CI's
# 20 minutes): --emulate's set-up worker (engine_emulation_test), the standalone emulators and
# the FCI server with its protocol client (served_fci_test). Builds in
# build-tsan/ with clang 14 (-O2, no debug info, only these targets: at -O1 the real-time test's
# world loop overran its 1 ms under TSan, compute p99 1.4 ms, and its verdicts changed), runs
# them one at a time (several are real-time), fails on any report. The *_alloc_test binaries are
# not among them: their counting allocator replaces malloc, as TSan's runtime does.
#   scripts/tsan.sh               build, then run
#   scripts/tsan.sh --build-only  build only (scripts/test.sh builds it while the suite runs)
set -euo pipefail
cd "$(dirname "$0")/.."
targets=(
  runtime_buffers_test arm_model_threads_test
  engine_realtime_threads_test engine_realtime_glove_test engine_realtime_calibration_test
  rdt_ft_sensor_test smp_hand_test svh_hand_test link_udp_endpoint_test fci_wire_test
  engine_station_threads_test
)
if [ -f build-tsan/CMakeCache.txt ] &&
  ! grep -q '^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++-14$' build-tsan/CMakeCache.txt; then
  rm -rf build-tsan  # configured with another compiler: start clean
fi
cmake -S . -B build-tsan -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=Release \
  "-DCMAKE_CXX_FLAGS_RELEASE=-O2 -DNDEBUG" -DHIL_TSAN=ON -DHIL_BUILD_BENCHMARKS=OFF > /dev/null
cmake --build build-tsan -j "$(nproc)" --target "${targets[@]}"
[ "${1:-}" = "--build-only" ] && exit 0
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1"
for t in "${targets[@]}"; do
  start=$(date +%s)
  echo "== ThreadSanitizer: $t"
  "build-tsan/tests/$t" --gtest_brief=1
  echo "   $t: $(($(date +%s) - start)) s"
done
