#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs the whole suite with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" --timeout 600 "$@"
# ThreadSanitizer over the threaded tests that fit CI's budget (scripts/tsan.sh says which).
bash scripts/tsan.sh
