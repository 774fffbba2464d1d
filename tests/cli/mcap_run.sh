#!/usr/bin/env bash
# `hil run --record` files read with the official MCAP reader (@mcap/core; tests/mcap/
# check_run.mjs checks channels, schemas, message counts per signal rate and time grids):
#   - a run that reached its end;
#   - a run interrupted by SIGTERM (SIGINT takes the same path): the file is still complete (summary and footer), with
#     exactly the samples of the simulated time reached (from the JSON result);
#   - a run killed with SIGKILL (nothing of hil runs after it): the official streaming reader
#     reads the file to its last complete chunk (tests/mcap/check_cut.mjs);
#   - a run whose recording cannot be written past 6 MiB (RLIMIT_FSIZE, the kernel refusing the
#     write with EFBIG as a full disk refuses it with ENOSPC): the recording stops, the run goes
#     on and its criteria are judged and reported, the scenario fails by its `recording` case
#     (exit 1, the message on the summary and in JUnit and JSON), and what reached the file is
#     readable to its last complete chunk.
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
# ---- SIGKILL -------------------------------------------------------------------------------
scenario killed 120.0
"$hil" run "$tmp/killed.yaml" --record "$tmp/rec" >/dev/null 2>&1 &
pid=$!
# Killed once three 4 MiB chunks are on disk, wherever the fourth is being written.
for _ in $(seq 600); do
  [ "$(stat -c %s "$tmp/rec/killed.mcap" 2>/dev/null || echo 0)" -gt 13000000 ] && break
  sleep 0.05
done
kill -KILL $pid
wait $pid; rc=$?
check "SIGKILL: the process died of it" '[ $rc -eq 137 ]'
# Three whole 4 MiB chunks hold about 83 500 samples (about 130 bytes a message record here; the
# scene at its default 50 Hz takes a tenth of the bytes).
check "SIGKILL: the streaming reader reads whole chunks up to the cut" \
  '(cd tests/mcap && node check_cut.mjs "$tmp/rec/killed.mcap" 80000)'

# ---- a write that fails --------------------------------------------------------------------------
scenario full 8.0
(
  trap '' XFSZ  # ignored, as inherited by hil: the write fails with EFBIG instead of killing it
  ulimit -f 6144  # KiB: the header and a chunk fit, the second chunk does not
  exec "$hil" run "$tmp/full.yaml" --record "$tmp/rec" --json "$tmp/full.json" \
    --junit "$tmp/full.xml" >"$tmp/full.out" 2>&1
); rc=$?
check "write failure: exit 1" '[ $rc -eq 1 ]'
check "write failure: the summary says the recording failed and why" \
  'grep -q "RECORDING FAILED: the recording stopped at t = .* s: .*File too large" "$tmp/full.out"'
check "write failure: the run went on to its end and its criterion passed" \
  'python3 -c "import json,sys; s = json.load(open(sys.argv[1]))[\"scenarios\"][0]; sys.exit(0 if s[\"completed\"] and s[\"simulated_s\"] == 8 and all(c[\"passed\"] for c in s[\"criteria\"]) and \"File too large\" in s[\"recording_error\"] else 1)" "$tmp/full.json"'
check "write failure: JUnit has the failing recording case" \
  'grep -q "name=\"recording\" time=\"0\">" "$tmp/full.xml" && grep -q "type=\"recording\"" "$tmp/full.xml"'
check "write failure: the file stayed within the limit" '[ "$(stat -c %s "$tmp/rec/full.mcap")" -le $((6144 * 1024)) ]'
# One whole chunk (about 27 500 samples beside the scene) made it before the limit.
check "write failure: what reached the file reads to its last complete chunk" \
  '(cd tests/mcap && node check_cut.mjs "$tmp/rec/full.mcap" 26000)'
exit $fail
