#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs the whole suite with CTest, then the
# ThreadSanitizer build of the threaded tests (scripts/tsan.sh says which).
#
# The ThreadSanitizer build compiles while the suite runs, under SCHED_IDLE: the kernel gives it
# only CPU time nothing else wants, which the suite leaves plenty of (its real-time and emulator
# tests wait on the wall clock, and RUN_SERIAL ones run alone), so it never delays a test. Its
# output goes to build-tsan.log, shown if it fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
chrt --idle 0 bash scripts/tsan.sh --build-only > build-tsan.log 2>&1 &
tsan_build=$!
suite=0
ctest --test-dir build --output-on-failure -j "$(nproc)" --timeout 600 "$@" || suite=$?
if ! wait "$tsan_build"; then
  cat build-tsan.log
  echo "test.sh: the ThreadSanitizer build failed"
  exit 1
fi
bash scripts/tsan.sh
exit "$suite"
