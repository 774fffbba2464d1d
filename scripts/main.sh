#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the CI scenario set
# (scenarios/ci) faster than real time, with JUnit, JSON and an HTML report (index.html) in
# build/results/ and a summary table on stdout. Exit status: hil run's (0 all criteria passed, 1 some failed,
# 2 bad input). Extra arguments go to hil run (e.g. --jobs 2, --record build/results/mcap).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh hil  # the main job needs the command only, not the tests and benchmarks
mkdir -p build/results
status=0
./build/hil/hil run scenarios/ci --junit build/results/ci-junit.xml \
  --json build/results/ci.json --report build/results/report "$@" || status=$?
echo "main: report in build/results/report/index.html (JUnit: build/results/ci-junit.xml," \
  "JSON: build/results/ci.json)"
exit "$status"
