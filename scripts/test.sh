#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs the whole suite with CTest, then the
# ThreadSanitizer build of the threaded tests (scripts/tsan.sh says which). (scripts/asan.sh,
# ASan + UBSan over the cheap subset and the wire decoders' fuzz corpora, is not in it yet: its
# build costs 5 CPU-minutes that CI's 20 minutes do not have; README "Tests".)
#
# In two phases, because real-time tests need a machine nothing else saturates:
#   1. every test but those labelled `realtime`, in parallel;
#   2. the `realtime` tests (the real-time runtime, the FCI server, the stations over UDP, hil
#      bench and hil emulate against their emulators), one at a time;
# and beside both the ThreadSanitizer build, under SCHED_IDLE (it gets only CPU time nothing
# else wants; many tests wait on sockets, emulators and the wall clock) and pinned to the last
# CPU, so that during phase 2 one core is always free for the real-time loops. On this project's
# 2-core VM (kernel without preemption, HZ 250) a load on both cores, even SCHED_IDLE, stalls a
# waiting thread for 10 ms and more, enough for FCI's 20 missed commands; a load pinned to one
# core does not (README "Real time": a 1 ms sleeper's lateness, measured). After phase 2 the
# build gets every core, then the TSan runs go, alone. Its output goes to build-sanitizers.log,
# shown if it fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cpus=$(nproc)
# setsid: its own process group, so that every compiler it starts can be given all CPUs later.
setsid taskset -c "$((cpus - 1))" chrt --idle 0 bash scripts/tsan.sh --build-only \
  > build-sanitizers.log 2>&1 &
sanitizer_builds=$!
suite=0
ctest --test-dir build --output-on-failure -j "$cpus" --timeout 600 -LE realtime "$@" ||
  suite=$?
ctest --test-dir build --output-on-failure --timeout 600 -L realtime "$@" || suite=$?
for pid in $(pgrep -g "$sanitizer_builds" || true); do
  taskset -a -p -c "0-$((cpus - 1))" "$pid" > /dev/null 2>&1 || true
done
if ! wait "$sanitizer_builds"; then
  cat build-sanitizers.log
  echo "test.sh: the ThreadSanitizer build failed"
  exit 1
fi
bash scripts/tsan.sh
exit "$suite"
