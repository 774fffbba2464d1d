#!/usr/bin/env bash
# scenarios/soak (every fault the bench can inject, README "Soak") passes on seeds 1-3: CI's
# share of the 10-seed sweep the README reports. One JUnit suite per scenario and seed; the
# negative control link-cut-hold-off fails exactly its listed criteria on every seed (its
# `expect` case passes) while every other suite has no failure.
#   bash tests/cli/soak_seeds.sh path/to/hil   (from the repository root)
source "$(dirname "$0")/lib/harness.bash" "$@"
"$hil" run scenarios/soak --seeds 1-3 --jobs 2 --junit "$tmp/soak.xml" --json "$tmp/soak.json" \
  >"$tmp/out" 2>"$tmp/err"; rc=$?
check "soak passes on seeds 1-3 (exit 0, got $rc)" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || cat "$tmp/out" "$tmp/err"
scenarios=$(ls scenarios/soak/*.yaml | wc -l)
check "26 soak scenarios or more (found $scenarios)" '[ "$scenarios" -ge 26 ]'
check "a suite per scenario and seed (3 x $scenarios)" \
  '[ "$(grep -c "<testsuite name=\"[^\"]*\[seed=[123]\]\"" "$tmp/soak.xml")" -eq $((3 * scenarios)) ]'
# Per run: the scenario's verdict, and which criteria failed.
python3 - "$tmp/soak.json" >"$tmp/runs" <<'PY'
import json, sys
for s in json.load(open(sys.argv[1]))["scenarios"]:
    failed = sorted(c["id"] for c in s["criteria"] if not c["passed"])
    print(s["name"], s["seed"], "pass" if s["passed"] else "FAIL", ",".join(failed) or "-")
PY
check "every run passed" '! grep -q " FAIL " "$tmp/runs"'
control="drift-10cm,drift-1cm,drift-3cm,left-holds-fast,right-holds-fast,right-holds-slow"
for seed in 1 2 3; do
  check "link-cut-hold-off, seed $seed: exactly the hold and drift criteria failed" \
    'grep -qx "link-cut-hold-off $seed pass $control" "$tmp/runs"'
done
check "no other run failed a criterion" \
  '[ "$(grep -v "^link-cut-hold-off " "$tmp/runs" | grep -vc " pass -$")" -eq 0 ]'
exit $fail
