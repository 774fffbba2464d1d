#!/usr/bin/env bash
# The recorder's MCAP files read with the official reader (@mcap/core, Node.js): writes the known
# sample with record_sample_writer and runs tests/mcap/check.mjs on it (indexed reader on the
# file, streaming reader on the file and on a copy cut mid-chunk).
#
# Usage (from the repository root): bash tests/cli/mcap_reader.sh PATH/TO/hil
#   or: bash tests/cli/mcap_reader.sh PATH/TO/record_sample_writer
# CTest passes the hil binary; the sample writer is then looked up beside it in the build tree
# (<build>/tests/record_sample_writer). Node.js and npm are required (Debian: nodejs, npm); when
# either is missing this test fails, it does not skip.
set -u
arg="${1:?usage: mcap_reader.sh PATH/TO/hil|PATH/TO/record_sample_writer}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"

if [ "$(basename "$arg")" = record_sample_writer ]; then
  writer="$arg"
else
  writer="$(dirname "$arg")/../tests/record_sample_writer"
fi
if [ ! -x "$writer" ]; then
  echo "FAIL: record_sample_writer not found at $writer (build the record_sample_writer target)" >&2
  exit 1
fi
for tool in node npm; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "FAIL: '$tool' is not installed; this test needs Node.js >= 18 and npm (Debian: apt-get install nodejs npm)" >&2
    exit 1
  fi
done

mcap_dir="$root/tests/mcap"
pinned="$(node -e 'console.log(require(process.argv[1]).dependencies["@mcap/core"])' "$mcap_dir/package.json")"
installed="$(node -e 'try { console.log(require(process.argv[1]).version) } catch { console.log("") }' \
  "$mcap_dir/node_modules/@mcap/core/package.json" 2>/dev/null)"
# npm ci deletes node_modules before installing; skip it when the pinned version is already
# there, so the test also runs offline once installed.
if [ "$installed" != "$pinned" ]; then
  if ! (cd "$mcap_dir" && npm ci --prefer-offline --no-audit --no-fund --loglevel=error); then
    echo "FAIL: npm ci in tests/mcap failed (is the npm registry reachable?)" >&2
    exit 1
  fi
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
out="$tmp/sample.mcap"
if ! "$writer" "$out"; then
  echo "FAIL: record_sample_writer exited non-zero" >&2
  exit 1
fi

# Same input, same bytes: a second run must give an identical file.
if ! "$writer" "$tmp/again.mcap" || ! cmp -s "$out" "$tmp/again.mcap"; then
  echo "FAIL: two runs of record_sample_writer gave different files" >&2
  exit 1
fi

(cd "$mcap_dir" && node check.mjs "$out")
