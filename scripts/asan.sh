#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer over the cheap subset: the tests that need only
# the controllers (the paper's control laws, the arm model, the filters, the hand mapping, the
# F/T calibration, the real-time buffers) or only the drivers (the RDT, SVH and SMP protocols
# and drivers against their wire emulators, the device URIs), plus the UDP link's codec, keys
# and clock: tests/CMakeLists.txt links them lean (HIL_LEAN_*_TESTS), so this tree compiles
# nothing above the drivers. Then the wire decoders' fuzz targets (RDT, SVH, SMP, the link's
# datagrams), built in the same tree, replay their committed corpora (scripts/fuzz.sh
# --replay). The YAML parsers' and the FCI decoder's targets link the whole bench (the device
# registry reaches every driver, emulator and the simulation), which this budget leaves to
# scripts/fuzz.sh. Builds in build-asan/ with clang 14 at -O1 (asserts on), runs each binary
# once; any report fails.
#   scripts/asan.sh               build, then run
#   scripts/asan.sh --build-only  build only (scripts/test.sh builds it while the suite runs)
set -euo pipefail
cd "$(dirname "$0")/.."
targets=(
  arm_model_test avatar_arm_controller_test operator_arm_controller_test filters_test
  hand_mapping_test limit_avoidance_test ft_calibration_test runtime_buffers_test
  rdt_protocol_test svh_protocol_test smp_protocol_test device_uri_test
  rdt_ft_sensor_test svh_hand_test smp_hand_test
  link_udp_wire_test link_udp_crypto_test link_udp_key_test link_udp_clock_test
)
fuzz_targets=(rdt_fuzz svh_fuzz smp_fuzz link_udp_fuzz)
if [ -f build-asan/CMakeCache.txt ] &&
  ! grep -q '^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++-14$' build-asan/CMakeCache.txt; then
  rm -rf build-asan  # configured with another compiler: start clean
fi
launcher=()
if [ -n "${HIL_CCACHE:-}" ]; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake -S . -B build-asan -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=Release \
  "-DCMAKE_CXX_FLAGS_RELEASE=-O1" -DHIL_STRICT=ON -DHIL_SANITIZE=ON -DHIL_FUZZ=ON \
  -DHIL_BUILD_BENCHMARKS=OFF \
  "${launcher[@]}" > /dev/null
cmake --build build-asan -j "$(nproc)" --target "${targets[@]}" "${fuzz_targets[@]}"
[ "${1:-}" = "--build-only" ] && exit 0
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp"
for t in "${targets[@]}"; do
  start=$(date +%s)
  echo "== ASan+UBSan: $t"
  "build-asan/tests/$t" --gtest_brief=1
  echo "   $t: $(($(date +%s) - start)) s"
done
HIL_FUZZ_BUILD_DIR=build-asan HIL_FUZZ_PREBUILT=1 bash scripts/fuzz.sh --replay "${fuzz_targets[@]}"
