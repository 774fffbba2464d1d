#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs the whole suite with CTest, then the
# ThreadSanitizer build of the threaded tests (scripts/tsan.sh says which). (scripts/asan.sh,
# ASan + UBSan over the cheap subset and the wire decoders' fuzz corpora, is not in it yet: its
# build costs 5 CPU-minutes that CI's 20 minutes do not have; README "Tests".)
#
# In two phases, because real-time tests need a machine nothing else saturates:
#   1. every test but those labelled `realtime`, in parallel;
#   2. the `realtime` tests (the real-time runtime, the FCI server, the stations over UDP, hil
#      bench and hil emulate against their emulators), one at a time.
# (engine_realtime_threads_test, label `tsan_run`, runs only in the TSan build: the same eight
# real-time cases, a minute each way.)
# Beside both the ThreadSanitizer tree compiles under SCHED_IDLE (it gets only CPU time nothing
# else wants; many tests wait on sockets, emulators and the wall clock), on every CPU during
# phase 1 and pinned to the last one during phase 2, so that a core is always free for the
# real-time loops: on this project's 2-core VM (kernel without preemption, HZ 250) a load on
# both cores, even SCHED_IDLE, stalls a waiting thread for 10 ms and more, enough for FCI's 20
# missed commands; a load pinned to one core does not (README "Real time": a 1 ms sleeper's
# lateness, measured). Then the build gets every CPU again and the TSan runs go, alone. Its
# output goes to build-sanitizers.log, shown if it fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cpus=$(nproc)
# setsid: a process group of its own, so that every compiler in it can be moved between CPUs.
setsid chrt --idle 0 bash scripts/tsan.sh --build-only > build-sanitizers.log 2>&1 &
sanitizer_builds=$!
lane_cpus() {  # the CPUs the sanitizer build may use from now on (twice: a compiler that ninja
  # starts while the first pass runs inherits ninja's old mask)
  for _ in 1 2; do
    for pid in $(pgrep -g "$sanitizer_builds" || true); do
      taskset -a -p -c "$1" "$pid" > /dev/null 2>&1 || true
    done
  done
}
suite=0
ctest --test-dir build --output-on-failure -j "$cpus" --timeout 600 -LE 'realtime|tsan_run' "$@" ||
  suite=$?
lane_cpus "$((cpus - 1))"
ctest --test-dir build --output-on-failure --timeout 600 -L realtime "$@" || suite=$?
lane_cpus "0-$((cpus - 1))"
if ! wait "$sanitizer_builds"; then
  cat build-sanitizers.log
  echo "test.sh: the ThreadSanitizer build failed"
  exit 1
fi
bash scripts/tsan.sh
exit "$suite"
