#!/usr/bin/env bash
# Every shipped scenario of scenarios/ci and scenarios/safety passes on seeds 1-3 too, not only
# on the seed in its file (issue 19: grasp-carry-bar's brake depended on the seed). CI runs 3
# seeds to keep its time (about 20 s per seed for both sets on the 2-core machine, halved by
# --jobs 2); the README gives the 10-seed figures. One JUnit suite per scenario and seed.
#   bash tests/cli/scenario_seeds.sh path/to/hil   (from the repository root)
source "$(dirname "$0")/lib/harness.bash" "$@"
"$hil" run scenarios/ci scenarios/safety --seeds 1-3 --jobs 2 --junit "$tmp/seeds.xml" \
  >"$tmp/out" 2>"$tmp/err"; rc=$?
check "ci + safety pass on seeds 1-3 (exit 0, got $rc)" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || cat "$tmp/out" "$tmp/err"
scenarios=$(ls scenarios/ci/*.yaml scenarios/safety/*.yaml | wc -l)
check "a suite per scenario and seed (3 x $scenarios)" \
  '[ "$(grep -c "<testsuite name=\"[^\"]*\[seed=[123]\]\"" "$tmp/seeds.xml")" -eq $((3 * scenarios)) ]'
exit $fail
