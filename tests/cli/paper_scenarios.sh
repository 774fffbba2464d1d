#!/usr/bin/env bash
# scenarios/paper (the paper's evaluation, issue 18) end to end:
#   - the set passes on each file's seed (the README gives the 10-seed figures);
#   - the user study's mode 2 criteria are not vacuous: the same run with input: haptics (mode 1)
#     fails exactly its no-feedback and no-brake criteria; Fig. 7's baseline with the F/T-based
#     command on fails its effort criteria; mode 3 with its trigger released during the descent
#     leaves the avatar hands above the parts (the grasps fail);
#   - the Fig. 6 and Fig. 7 charts in the report of their scenarios, drawn in headless Chromium;
#   - bad input of the control modes: exit 2 at file:line:column.
# Run from the repository root: bash tests/cli/paper_scenarios.sh path/to/hil
source "$(dirname "$0")/lib/harness.bash" "$@"

"$hil" run scenarios/paper --jobs 2 --junit "$tmp/paper.xml" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "scenarios/paper pass (exit 0, got $rc)" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || cat "$tmp/out" "$tmp/err"

# Mode 2's criteria with the feedback switched back on: tau_h and the brakes appear.
sed -e "s|fixtures/|$PWD/fixtures/|g" -e 's/input: no_haptics/input: haptics/' \
  scenarios/paper/peg-in-hole-no-haptics.yaml >"$tmp/mode1.yaml"
"$hil" run "$tmp/mode1.yaml" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "mode 2's scenario in mode 1: exit 1" '[ $rc -eq 1 ]'
for id in no-feedback-right no-feedback-left no-brake-left no-brake-right no-brake-cmd-left; do
  check "mode 2's scenario in mode 1: $id fails" 'grep -q "FAIL $id (signal)" "$tmp/out"'
done
check "mode 2's scenario in mode 1: nothing else fails" '[ "$(grep -c "    FAIL " "$tmp/out")" -eq 5 ]'

# Mode 3's clutch in the loop: the trigger released at 4 s, during the hands' descent to the
# parts, leaves the avatar hands above them: the grasps and the insertion fail.
sed -e "s|fixtures/|$PWD/fixtures/|g" -e 's/trigger: \[\[0.2, 19.0\]\]/trigger: [[0.2, 4.0]]/g' \
  scenarios/paper/peg-in-hole-vr.yaml >"$tmp/vr-released.yaml"
"$hil" run "$tmp/vr-released.yaml" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "VR trigger released during the descent: the grasps fail" \
  '[ $rc -eq 1 ] && grep -q "FAIL peg-held (grasp)" "$tmp/out" && grep -q "FAIL part-held (grasp)" "$tmp/out"'

# Fig. 7's baseline with the F/T-based command switched back on: its effort criteria fail.
sed -e "s|fixtures/|$PWD/fixtures/|g" -e 's/force_gain: 0.0/force_gain: 1.0/' \
  scenarios/paper/fig7-effort-gravity-only.yaml >"$tmp/fig7-ft-on.yaml"
"$hil" run "$tmp/fig7-ft-on.yaml" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "Fig. 7 baseline with tau_cmd on: its effort criteria fail" \
  '[ $rc -eq 1 ] && grep -q "FAIL right-palm-force-higher (signal)" "$tmp/out" && grep -q "FAIL left-palm-force-higher (signal)" "$tmp/out"'

# The report of the figures' scenarios: Fig. 6 (predictive-model-right) and Fig. 7
# (palm-normal-force) drawn by headless Chromium without a script error (as tests/cli/report.sh
# checks the others; skipped, saying so, where no Chromium runs).
"$hil" run scenarios/paper/predictive-model-lead.yaml scenarios/paper/fig7-effort-gravity-only.yaml \
  --jobs 2 --no-progress --report "$tmp/report" >"$tmp/out" 2>&1
browser=""
for b in chromium chromium-browser; do command -v "$b" >/dev/null 2>&1 && { browser="$b"; break; }; done
if [ -z "$browser" ]; then
  echo "SKIP: no chromium on the PATH; the Fig. 6 and Fig. 7 pages were written, not opened"
else
  for pair in predictive-model-lead:predictive-model-right fig7-effort-gravity-only:palm-normal-force; do
    page="${pair%%:*}" chart="${pair##*:}"
    check "$page: the $chart chart is on the page" \
      'grep -q "\"id\":\"$chart\",\"title\"" "$tmp/report/$page.html"'
    timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
      --disable-background-networking --disable-component-update --disable-sync \
      --disable-dev-shm-usage --user-data-dir="$tmp/profile-$page" --virtual-time-budget=15000 \
      --dump-dom "file://$tmp/report/$page.html" >"$tmp/dom.html" 2>/dev/null
    body=$(grep -o '<body[^>]*>' "$tmp/dom.html" | head -1)
    charts=$(grep -o '"id":"[a-z0-9-]*","title"' "$tmp/report/$page.html" | wc -l)
    check "$page: Chromium drew all $charts charts without a script error ($body)" \
      'grep -q "data-status=\"ok\"" <<<"$body" && grep -q "data-js-errors=\"0\"" <<<"$body" && grep -q "data-charts=\"$charts\"" <<<"$body"'
  done
fi

# Bad input.
base="scenario: x\nduration: 1\nworld: $PWD/fixtures/worlds/bimanual.yaml\ncriteria:\n  - {type: no_reflex, arm: all}\n"
printf "${base}operator:\n  right: {input: gamepad}\n" >"$tmp/bad-input.yaml"
"$hil" run "$tmp/bad-input.yaml" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "unknown input: exit 2 at its line and column" \
  '[ $rc -eq 2 ] && grep -q "^$tmp/bad-input.yaml:7:18: .*gamepad" "$tmp/err"'
printf "${base}operator:\n  right: {input: no_haptics, trigger: [[0, 1]]}\n" >"$tmp/bad-trigger.yaml"
"$hil" run "$tmp/bad-trigger.yaml" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "a trigger without a VR controller: exit 2 at its line and column" \
  '[ $rc -eq 2 ] && grep -q "^$tmp/bad-trigger.yaml:7:30: .*VR controller" "$tmp/err"'
printf "${base}operator:\n  right: {input: vr_controller, trigger: [[2, 1]], button: [1, 0.5]}\n" >"$tmp/bad-vr.yaml"
"$hil" run "$tmp/bad-vr.yaml" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "a release before its press and button presses out of order: exit 2, both named" \
  '[ $rc -eq 2 ] && grep -q "trigger\[0\]: the release must follow the press" "$tmp/err" && grep -q "button\[1\] must be later" "$tmp/err"'
exit $fail
