#!/usr/bin/env bash
# `hil run --seeds`: bad lists and --seed with --seeds exit 2 with the reason and run nothing; a
# sweep names its JUnit suites <scenario>[seed=N] and its recordings and report pages
# <scenario>-seedN.*, with no leftovers; one seed keeps today's names exactly; --shard splits
# the file x seed pairs, each shard's JUnit file is valid on its own (tests/cli/junit_schema.xsd)
# and together they hold every pair once. Verdicts are not judged here (scenario tests do).
#   bash tests/cli/seeds.sh path/to/hil   (from the repository root)
source "$(dirname "$0")/lib/harness.bash" "$@"
xsd=tests/cli/junit_schema.xsd
a=scenarios/ci/avatar-init-fade.yaml
b=scenarios/ci/hands-follow-gloves.yaml
suites() { grep -o '<testsuite name="[^"]*"' "$1" | sed 's/<testsuite name="//; s/"$//' | sort; }

# ---- bad input: exit 2, the reason, nothing run ------------------------------------------------
bad() {  # name expected-message args...
  local name="$1" msg="$2"; shift 2
  "$hil" run "$a" --junit "$tmp/bad.xml" "$@" >"$tmp/out" 2>"$tmp/err"; local rc=$?
  check "$name: exit 2 (got $rc)" '[ $rc -eq 2 ]'
  check "$name: says '$msg'" 'grep -qF -- "$msg" "$tmp/err"'
  check "$name: nothing run" '[ ! -e "$tmp/bad.xml" ]'
}
bad "--seed with --seeds" "--seed and --seeds exclude each other" --seed 1 --seeds 1-2
bad "reversed range" "'5-3': a range A-B needs A <= B" --seeds 5-3
bad "empty item" "an empty item" --seeds 1,,2
bad "empty list" "no seeds" --seeds ""
bad "seed twice" "seed 2 is named twice" --seeds 1-3,2
bad "not a number" "'x': expected seeds N or ranges A-B" --seeds 1,x

# ---- a sweep: names and files --------------------------------------------------------------------
"$hil" run "$a" --seeds 1-2 --junit "$tmp/s.xml" --json "$tmp/s.json" --record "$tmp/rec" \
  --report "$tmp/rep" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "sweep ran (exit 0 or 1, got $rc)" '[ $rc -le 1 ]'
check "sweep: JUnit valid" 'xmllint --noout --schema "$xsd" "$tmp/s.xml" 2>/dev/null'
check "sweep: suites named with their seeds" \
  '[ "$(suites "$tmp/s.xml" | tr "\n" " ")" = "avatar-init-fade[seed=1] avatar-init-fade[seed=2] " ]'
check "sweep: one recording per seed, nothing else left" \
  '[ "$(ls -A "$tmp/rec" | tr "\n" " ")" = "avatar-init-fade-seed1.mcap avatar-init-fade-seed2.mcap " ]'
check "sweep: JUnit names the moved recordings" \
  'grep -qF "value=\"$tmp/rec/avatar-init-fade-seed2.mcap\"" "$tmp/s.xml"'
check "sweep: one report page per seed" \
  '[ -s "$tmp/rep/avatar-init-fade-seed1.html" ] && [ -s "$tmp/rep/avatar-init-fade-seed2.html" ] && [ ! -e "$tmp/rep/avatar-init-fade.html" ]'
check "sweep: the index links both pages" \
  'grep -qF "href=\"avatar-init-fade-seed1.html\"" "$tmp/rep/index.html" && grep -qF "href=\"avatar-init-fade-seed2.html\"" "$tmp/rep/index.html"'
check "sweep: JSON has the grouped section" 'grep -qF "\"sweep\": {" "$tmp/s.json"'
check "sweep: summary grouped (one row, 2 runs)" 'grep -qE "^avatar-init-fade +2 +" "$tmp/out"'

# ---- one seed: today's names ---------------------------------------------------------------------
"$hil" run "$a" --seeds 4 --junit "$tmp/one.xml" --json "$tmp/one.json" --record "$tmp/rec1" \
  >"$tmp/out1" 2>&1
"$hil" run "$a" --seed 4 --junit "$tmp/seed.xml" --record "$tmp/rec2" >/dev/null 2>&1
check "one seed: suite named as today" '[ "$(suites "$tmp/one.xml")" = "avatar-init-fade" ]'
check "one seed: recording named as today" '[ "$(ls -A "$tmp/rec1")" = "avatar-init-fade.mcap" ]'
check "one seed: the same recording as --seed 4" 'cmp -s "$tmp/rec1/avatar-init-fade.mcap" "$tmp/rec2/avatar-init-fade.mcap"'
check "one seed: seed property 4" 'grep -qF "<property name=\"seed\" value=\"4\"/>" "$tmp/one.xml"'
check "one seed: no sweep section" '! grep -qF "\"sweep\"" "$tmp/one.json"'

# ---- shards of a sweep ---------------------------------------------------------------------------
# 2 files x seeds 1,3 = 4 pairs; sorted (a,1) (a,3) (b,1) (b,3); shard 1/3 gets (a,1) (b,3).
for k in 1 2 3; do
  "$hil" run "$b" "$a" --seeds 3,1 --shard "$k/3" --junit "$tmp/shard$k.xml" >/dev/null 2>&1
  check "shard $k/3: JUnit valid on its own" 'xmllint --noout --schema "$xsd" "$tmp/shard$k.xml" 2>/dev/null'
done
check "shard 1/3 by hand" \
  '[ "$(suites "$tmp/shard1.xml" | tr "\n" " ")" = "avatar-init-fade[seed=1] hands-follow-gloves[seed=3] " ]'
all=$(cat "$tmp"/shard?.xml >"$tmp/cat"; suites "$tmp/cat" | tr "\n" " ")
check "shards together: every pair once" \
  '[ "$all" = "avatar-init-fade[seed=1] avatar-init-fade[seed=3] hands-follow-gloves[seed=1] hands-follow-gloves[seed=3] " ]'
exit $fail
