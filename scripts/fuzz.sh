#!/usr/bin/env bash
# The libFuzzer targets of tests/fuzz/ (tests/fuzz/README.md). Builds them in build-fuzz/ with
# clang (HIL_FUZZ=ON: ASan + UBSan + coverage; only the fuzz targets and what they link), then:
#   scripts/fuzz.sh --replay [TARGET...]          every target (or those named) over its
#                                                 committed corpus (tests/fuzz/corpus/TARGET/),
#                                                 each input once; fails on any crash,
#                                                 sanitizer report or broken property
#   scripts/fuzz.sh --campaign SECONDS [TARGET..]  a campaign per target (all when none named),
#                                                 SECONDS each, from the committed corpus into a
#                                                 scratch one, then merged back (-merge=1) into
#                                                 tests/fuzz/corpus/TARGET/
#   scripts/fuzz.sh --build                       only configure and build
# A crash leaves its input in build-fuzz/artifacts/ (replay: build-fuzz/tests/fuzz/TARGET FILE).
# HIL_FUZZ_BUILD_DIR=DIR with HIL_FUZZ_PREBUILT=1: use the targets already built in DIR (as
# scripts/asan.sh builds the wire decoders' targets in build-asan/) and build nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
bdir="${HIL_FUZZ_BUILD_DIR:-build-fuzz}"

TARGETS=(fci_fuzz link_udp_fuzz rdt_fuzz scenario_fuzz smp_fuzz svh_fuzz uri_fuzz
  calibration_fuzz world_fuzz)
# Per target: the longest input worth mutating, and how long one input may take [s] (the YAML
# targets go through yaml-cpp, which is not instrumented and slow on deep nesting).
declare -A MAX_LEN=([fci_fuzz]=1024 [link_udp_fuzz]=1024 [rdt_fuzz]=256 [scenario_fuzz]=8192
  [smp_fuzz]=512 [svh_fuzz]=512 [uri_fuzz]=512 [calibration_fuzz]=2048 [world_fuzz]=4096)
declare -A TIMEOUT=([scenario_fuzz]=10 [calibration_fuzz]=10 [world_fuzz]=10)

mode="${1:-}"
case "$mode" in
  --replay | --build)
    shift
    if (($#)); then TARGETS=("$@"); fi
    ;;
  --campaign)
    seconds="${2:-}"
    if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -eq 0 ]; then
      echo "fuzz.sh: --campaign needs a number of seconds > 0" >&2
      exit 2
    fi
    shift 2
    if (($#)); then TARGETS=("$@"); fi
    ;;
  *)
    echo "usage: scripts/fuzz.sh --replay [TARGET...] | --campaign SECONDS [TARGET...] | --build" >&2
    exit 2
    ;;
esac

# -O0 for what is only linked (tests/fuzz/CMakeLists.txt compiles the parsers at -O1 with the
# sanitizers); no -DNDEBUG: asserts stay on.
if [ -z "${HIL_FUZZ_PREBUILT:-}" ]; then
  bash scripts/deps.sh  # clang 14 and its runtime libraries (libFuzzer, the sanitizers) too
  launcher=()
  if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
  cmake -S . -B "$bdir" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=Release \
    "-DCMAKE_CXX_FLAGS_RELEASE=-O0" -DHIL_FUZZ=ON -DHIL_BUILD_TESTS=OFF \
    -DHIL_BUILD_BENCHMARKS=OFF "${launcher[@]}" > /dev/null
  cmake --build "$bdir" -j "$(nproc)" --target "${TARGETS[@]}"
fi
[ "$mode" = "--build" ] && exit 0

export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
mkdir -p "$bdir/artifacts"
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }'; }
total_start=$(now)

for t in "${TARGETS[@]}"; do
  bin="$bdir/tests/fuzz/$t"
  corpus="tests/fuzz/corpus/$t"
  opts=(-max_len="${MAX_LEN[$t]}" -timeout="${TIMEOUT[$t]:-5}" -rss_limit_mb=2048
    -artifact_prefix="$bdir/artifacts/$t-")
  if [ "$mode" = "--replay" ]; then
    if [ ! -d "$corpus" ]; then
      echo "fuzz: $t has no committed corpus ($corpus)" >&2
      exit 1
    fi
    n=$(find "$corpus" -type f | wc -l)
    start=$(now)
    # -runs=0: run every input of the corpus once, fuzz nothing.
    if ! "$bin" "${opts[@]}" -runs=0 "$corpus" > "$bdir/artifacts/$t.log" 2>&1; then
      cat "$bdir/artifacts/$t.log" >&2
      echo "fuzz: $t failed on its committed corpus (log above)" >&2
      exit 1
    fi
    printf 'fuzz: %-17s %5d inputs  %6.2f s  %s\n' "$t" "$n" "$(since "$start")" \
      "$(grep -o 'cov: [0-9]* ft: [0-9]*' "$bdir/artifacts/$t.log" | tail -1)"
  else
    scratch="build-fuzz/campaign/$t"
    rm -rf "$scratch" "$scratch.merged"
    mkdir -p "$scratch" "$scratch.merged" "$corpus"
    before=$(find "$corpus" -type f | wc -l)
    log="build-fuzz/campaign/$t.log"
    echo "fuzz: $t, $seconds s campaign from $before inputs (log: $log)"
    status=0
    "$bin" "${opts[@]}" -max_total_time="$seconds" -print_final_stats=1 "$scratch" "$corpus" \
      > "$log" 2>&1 || status=$?
    grep -E '^#[0-9]+.*DONE|^Done|stat::number_of_executed_units' "$log" | tail -3 || true
    # Minimise the committed corpus and what the campaign found into one set that keeps every
    # edge covered (-use_counters=0: an input that only runs a loop more often adds nothing).
    "$bin" "${opts[@]}" -merge=1 -use_counters=0 "$scratch.merged" "$corpus" "$scratch" \
      > "$log.merge" 2>&1
    rm -rf "$corpus"
    mv "$scratch.merged" "$corpus"
    after=$(find "$corpus" -type f | wc -l)
    echo "fuzz: $t corpus $before -> $after inputs after merge ($(cat "$corpus"/* | wc -c) bytes)"
    if [ "$status" -ne 0 ]; then
      echo "fuzz: $t found something (exit $status): $log, build-fuzz/artifacts/$t-*" >&2
      exit 1
    fi
  fi
done
echo "fuzz: ${mode#--} done, $(since "$total_start") s in total"
