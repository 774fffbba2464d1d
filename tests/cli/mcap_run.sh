#!/usr/bin/env bash
# `hil run --record` files read with the official MCAP reader (@mcap/core; tests/mcap/
# check_run.mjs checks channels, schemas, message counts per signal rate and time grids):
#   - a run that reached its end;
#   - a run interrupted by SIGTERM (SIGINT takes the same path): the file is still complete (summary and footer), with
#     exactly the samples of the simulated time reached (from the JSON result).
# Node.js and npm are required (tests/cli/mcap_reader.sh installs the pinned @mcap/core).
# Run from the repository root: bash tests/cli/mcap_run.sh path/to/hil
source "$(dirname "$0")/lib/harness.bash" "$@"
if [ ! -d tests/mcap/node_modules/@mcap/core ]; then
  (cd tests/mcap && npm ci --prefer-offline --no-audit --no-fund --loglevel=error) || {
    echo "FAIL: npm ci in tests/mcap failed"; exit 1; }
fi
scenario() {  # name duration
  printf "scenario: %s\nduration: %s\nworld: %s/fixtures/worlds/bimanual.yaml\noperator:\n  right:\n    hand:\n      - {t: 0.0, pose: start}\n      - {t: 1.0, offset: [0.05, 0.0, 0.03]}\ncriteria:\n  - {type: no_reflex, arm: all}\n" \
    "$1" "$2" "$PWD" >"$tmp/$1.yaml"
}

scenario whole 2.0
"$hil" run "$tmp/whole.yaml" --record "$tmp/rec" >/dev/null 2>&1; rc=$?
check "a 2 s run passes" '[ $rc -eq 0 ]'
check "the official reader accepts it, with 2 s of every signal" \
  '(cd tests/mcap && node check_run.mjs "$tmp/rec/whole.mcap" 2.0)'

scenario interrupted 120.0
"$hil" run "$tmp/interrupted.yaml" --record "$tmp/rec" --json "$tmp/i.json" >/dev/null 2>&1 &
pid=$!
# Interrupt once the run is under way (its first chunks are on disk), however slow the start-up.
for _ in $(seq 300); do
  [ "$(stat -c %s "$tmp/rec/interrupted.mcap" 2>/dev/null || echo 0)" -gt 200000 ] && break
  sleep 0.1
done
kill -TERM $pid  # a script's background job ignores SIGINT; SIGTERM takes the same path
wait $pid; rc=$?
check "SIGTERM: exit 1 (the run broke off)" '[ $rc -eq 1 ]'
reached=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["scenarios"][0]["simulated_s"])' "$tmp/i.json")
check "SIGTERM: the run stopped early ($reached s simulated)" \
  'python3 -c "import sys; sys.exit(0 if 0 < float(sys.argv[1]) < 120 else 1)" "$reached"'
check "SIGTERM: the recording is complete and holds exactly the time reached" \
  '(cd tests/mcap && node check_run.mjs "$tmp/rec/interrupted.mcap" "$reached")'
exit $fail
