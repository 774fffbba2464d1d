#!/usr/bin/env bash
# Memory stays flat with scenario length (issue #5): the peak RSS of a recorded 600 s run of
# table-contact-feedback against a 20 s one, with /usr/bin/time -v (Debian package `time`).
# Takes about 1.5 min on a quiet 2-core machine and writes ~5 GB of MCAP to a temp folder
# (deleted afterwards). Usage: scripts/bench_memory.sh [path/to/hil]
set -euo pipefail
cd "$(dirname "$0")/.."
hil="${1:-build/hil/hil}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
rss() {  # duration -> peak RSS [kB]
  sed -e "s|^duration: .*|duration: $1|" -e "s|^world: fixtures/|world: $PWD/fixtures/|" \
    scenarios/ci/table-contact-feedback.yaml >"$tmp/s.yaml"
  /usr/bin/time -v "$hil" run "$tmp/s.yaml" --record "$tmp/rec" >/dev/null 2>"$tmp/time"
  rm -rf "$tmp/rec"
  sed -n 's/.*Maximum resident set size (kbytes): //p' "$tmp/time"
}
short=$(rss 20.0)
long=$(rss 600.0)
echo "peak RSS: 20 s run ${short} kB, 600 s run ${long} kB ($(( (long - short) * 100 / short )) % more)"
