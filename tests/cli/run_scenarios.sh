#!/usr/bin/env bash
# `hil run` end to end on the real scenario sets, and that the criteria are not vacuous:
#   - scenarios/ci and scenarios/safety pass (exit 0), with one JUnit test case per criterion
#     plus `completed` per scenario;
#   - breaking a behaviour on purpose makes the right criterion fail with expected vs actual:
#     with the avatar's collision thresholds raised out of reach the push no longer stops the
#     arm in time (push-reflex-recovery's `stops` fails; the arm, shoved, may still stop later
#     on a velocity limit); with hand feedback off grasp-carry-bar's and peg-in-hole's glove brakes
#     never engage;
#   - negative controls (`expect: {fail: [...]}`): tau_lo's gain 0 makes operator-limit-avoidance
#     fail as its control does, and the predictive model off predictive-limit-avoidance; a control whose listed criteria pass fails; an unknown id is
#     bad input;
#   - bad input: exit 2, file:line:column, nothing run;
#   - same seed, same recording bytes; another seed, other bytes.
# Run from the repository root: bash tests/cli/run_scenarios.sh path/to/hil
source "$(dirname "$0")/lib/harness.bash" "$@"

# 1. The sets pass; one test case per criterion.
"$hil" run scenarios/ci scenarios/safety --jobs 2 --junit "$tmp/all.xml" --json "$tmp/all.json" \
  >"$tmp/out" 2>"$tmp/err"; rc=$?
check "ci + safety pass (exit 0)" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || cat "$tmp/out"
criteria=$(cat scenarios/ci/*.yaml scenarios/safety/*.yaml | grep -cE "^  - \{?(id: [^,]+, )?type: |^  - type: ")
scenarios=$(ls scenarios/ci/*.yaml scenarios/safety/*.yaml | wc -l)
controls=$(cat scenarios/ci/*.yaml scenarios/safety/*.yaml | grep -c "^expect:")
cases=$(grep -c "<testcase " "$tmp/all.xml")
check "a testcase per criterion, completed per scenario, expect per negative control ($criteria + $scenarios + $controls)" \
  '[ "$cases" -eq $((criteria + scenarios + controls)) ]'
check "negative controls present and passing (expect cases without failure)" \
  '[ "$controls" -ge 2 ] && [ "$(grep -c "name=\"expect\" time=\"0\">" "$tmp/all.xml")" -eq "$controls" ] && ! grep -q "type=\"expect\"" "$tmp/all.xml"'

# A copy of a scenario with the sed expression $2 applied, its fixture paths made absolute
# (the copy lives in $tmp), run; its output in $tmp/out, its exit code in $rc.
run_variant() {  # scenario sed-expression name
  sed -e "s|^world: fixtures/|world: $PWD/fixtures/|" -e "s|motion: fixtures/|motion: $PWD/fixtures/|" \
      -e "$2" "$1" >"$tmp/$3.yaml"
  "$hil" run "$tmp/$3.yaml" >"$tmp/out" 2>"$tmp/err"; rc=$?
}

# 2. Reflex disabled (thresholds far above the 60 N push): `stops` must fail, saying so.
run_variant scenarios/safety/push-reflex-recovery.yaml \
  's/^events:/events:\n  - {id: no-reflex, at: 0.0, action: collision_thresholds, arm: avatar\/right, force: [500, 500, 500, 500, 500, 500], torque: [500, 500, 500, 500, 500, 500, 500]}/' \
  push-no-reflex
check "reflex disabled: exit 1" '[ $rc -eq 1 ]'
check "reflex disabled: 'stops' fails with expected vs actual" \
  'grep -qE "FAIL stops \(reflex\): expected avatar/right in a reflex within 0.020 s after .push., actual (no reflex|reflex 0\.(0[3-9]|[1-9]))" "$tmp/out"'

# 2b. Hand feedback off (the paper's study without haptic feedback): the brakes never engage,
# so grasp-carry-bar's and peg-in-hole's brakes-on fail while their grasps still hold.
no_feedback='s/^events:/controllers:\n  operator: {hand_feedback: false}\nevents:/'
run_variant scenarios/ci/grasp-carry-bar.yaml "$no_feedback" grasp-no-feedback
check "hand feedback off: exit 1" '[ $rc -eq 1 ]'
check "hand feedback off: 'brakes-on' fails, 'held' passes" \
  'grep -q "FAIL brakes-on (brake): expected right glove: index brake engaged" "$tmp/out" && ! grep -q "FAIL held" "$tmp/out"'
run_variant scenarios/ci/peg-in-hole.yaml "$no_feedback" peg-no-feedback
check "peg-in-hole, hand feedback off: exit 1" '[ $rc -eq 1 ]'
check "peg-in-hole, hand feedback off: only 'brakes-on' fails" \
  'grep -q "FAIL brakes-on (brake): expected left glove: index brake engaged" "$tmp/out" && [ "$(grep -c "FAIL" "$tmp/out")" -eq 2 ]'

# 2c. Negative controls. The operator's limit avoidance broken on purpose (tau_lo's gain 0)
# makes the positive scenario fail where its control says it must; and a control whose listed
# criteria pass (tau_lo switched back on) fails, naming them, while JUnit keeps each verdict.
run_variant scenarios/ci/operator-limit-avoidance.yaml \
  's/^operator:/controllers:\n  operator: {limit_avoidance_gain: 0}\noperator:/' olo-gain0
check "tau_lo gain 0: operator-limit-avoidance fails (exit 1)" '[ $rc -eq 1 ]'
check "tau_lo gain 0: the elbow reaches its limit and the arm stops" \
  'grep -q "FAIL no-stop (no_reflex)" "$tmp/out" && grep -q "FAIL elbow-margin (signal)" "$tmp/out" && grep -q "FAIL tau-lo-acts (signal)" "$tmp/out" && ! grep -q "FAIL operator-safe" "$tmp/out"'
sed -e "s|^world: fixtures/|world: $PWD/fixtures/|" -e 's/limit_avoidance: false/limit_avoidance: true/' \
  scenarios/ci/operator-limit-avoidance-off.yaml >"$tmp/olo-control-broken.yaml"
"$hil" run "$tmp/olo-control-broken.yaml" --junit "$tmp/control.xml" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "a control whose criteria pass: exit 1" '[ $rc -eq 1 ]'
check "a control whose criteria pass: says which" \
  'grep -q "PASS no-stop (no_reflex), expected to fail" "$tmp/out" && grep -q "FAIL" "$tmp/out"'
check "a control whose criteria pass: JUnit expect case fails, criteria pass" \
  'grep -q "type=\"expect\"" "$tmp/control.xml" && ! grep -q "type=\"no_reflex\"" "$tmp/control.xml"'
# The predictive model switched off in the positive scenario: the avatar's wrist runs into its
# limit, as in its control.
run_variant scenarios/ci/predictive-limit-avoidance.yaml 's/predictive_model: true/predictive_model: false/' pla-off
check "predictive model off: predictive-limit-avoidance fails (exit 1)" '[ $rc -eq 1 ]'
check "predictive model off: the avatar's wrist reaches its limit and the arm stops" \
  'grep -q "FAIL avatar-no-stop (no_reflex)" "$tmp/out" && grep -q "FAIL wrist-margin (signal)" "$tmp/out" && ! grep -q "FAIL within_limits-5" "$tmp/out"'
printf "scenario: x\nduration: 1\nworld: $PWD/fixtures/worlds/bimanual.yaml\ncriteria:\n  - {id: calm, type: no_reflex, arm: all}\nexpect: {fail: [calm, clam]}\n" >"$tmp/bad-expect.yaml"
"$hil" run "$tmp/bad-expect.yaml" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "expect naming an unknown criterion: exit 2 at its line and column" \
  '[ $rc -eq 2 ] && grep -q "^$tmp/bad-expect.yaml:6:23: expect: fail: no criterion has the id .clam." "$tmp/err"'

# 3. Bad input: nothing runs.
printf "scenario: x\nduration: 1\nworld: $PWD/fixtures/worlds/bimanual.yaml\ncriteria:\n  - {type: reflex, arm: avatar/right, after: nowhere, within: 0.1}\n" >"$tmp/bad.yaml"
"$hil" run "$tmp/bad.yaml" scenarios/ci >"$tmp/out" 2>"$tmp/err"; rc=$?
check "bad input: exit 2" '[ $rc -eq 2 ]'
check "bad input: file:line:column" 'grep -qE "^$tmp/bad.yaml:5:[0-9]+: " "$tmp/err"'
check "bad input: nothing run" '! grep -q "scenario " "$tmp/out"'

# 4. Determinism of the recording.
"$hil" run scenarios/safety/ft-sensor-faults.yaml --record "$tmp/a" >/dev/null 2>&1
"$hil" run scenarios/safety/ft-sensor-faults.yaml --record "$tmp/b" >/dev/null 2>&1
"$hil" run scenarios/safety/ft-sensor-faults.yaml --seed 12 --record "$tmp/c" >/dev/null 2>&1
check "same seed: identical recording bytes" 'cmp -s "$tmp/a/ft-sensor-faults.mcap" "$tmp/b/ft-sensor-faults.mcap"'
check "other seed: other bytes" '! cmp -s "$tmp/a/ft-sensor-faults.mcap" "$tmp/c/ft-sensor-faults.mcap"'
check "recording is not empty" '[ "$(stat -c %s "$tmp/a/ft-sensor-faults.mcap")" -gt 100000 ]'

# 5. --realtime paces to the wall clock and reports the pacing jitter.
printf "scenario: short\nduration: 0.5\nworld: $PWD/fixtures/worlds/bimanual.yaml\ncriteria:\n  - {type: no_reflex, arm: all}\n" >"$tmp/short.yaml"
"$hil" run "$tmp/short.yaml" --realtime --json "$tmp/rt.json" >/dev/null 2>&1
check "--realtime: a 0.5 s run takes at least 0.49 s and reports its pacing" \
  'python3 -c "
import json, sys
s = json.load(open(sys.argv[1]))[\"scenarios\"][0]
names = [f[\"name\"] for f in s[\"figures\"]]
sys.exit(0 if s[\"wall_s\"] >= 0.49 and \"pacing_max_late\" in names else 1)
" "$tmp/rt.json"'

exit $fail
