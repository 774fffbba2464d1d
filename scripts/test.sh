#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs the whole suite with CTest, then the
# ThreadSanitizer build of the threaded tests (scripts/tsan.sh says which). (scripts/asan.sh,
# ASan + UBSan over the cheap subset and the wire decoders' fuzz corpora, is not in it yet: its
# build costs 5 CPU-minutes that CI's 20 minutes do not have; README "Tests".)
#
# In two phases, because real-time tests need a machine nothing else saturates:
#   1. every test but those labelled `realtime`, in parallel, while the ThreadSanitizer tree
#      compiles beside them under SCHED_IDLE (the kernel gives it only CPU time nothing else
#      wants, which the suite leaves plenty of: many tests wait on sockets, emulators and the
#      wall clock); its output goes to build-sanitizers.log, shown if it fails;
#   2. the `realtime` tests (the real-time runtime, the FCI server, hil bench and hil emulate
#      against their emulators), one at a time with nothing beside them; then the TSan runs,
#      also alone.
# Why not the real-time tests beside the idle build too: on this project's 2-core VM (kernel
# without preemption, HZ 250) a load on both cores, even SCHED_IDLE, still stalls a waiting
# thread for 10 ms and more (README "Real time": a 1 ms sleeper's lateness, measured), enough
# for FCI's 20 missed commands.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
chrt --idle 0 bash scripts/tsan.sh --build-only > build-sanitizers.log 2>&1 &
sanitizer_builds=$!
suite=0
ctest --test-dir build --output-on-failure -j "$(nproc)" --timeout 600 -LE realtime "$@" ||
  suite=$?
if ! wait "$sanitizer_builds"; then
  cat build-sanitizers.log
  echo "test.sh: the ThreadSanitizer build failed"
  exit 1
fi
ctest --test-dir build --output-on-failure --timeout 600 -L realtime "$@" || suite=$?
bash scripts/tsan.sh
exit "$suite"
