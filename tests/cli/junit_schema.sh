#!/usr/bin/env bash
# `hil run --junit/--json`: the JUnit file validates against tests/cli/junit_schema.xsd (with
# xmllint, libxml2-utils) and agrees with itself (counts, one `completed` case per suite); the
# JSON parses (with node, when present); both are written after SIGINT/SIGTERM too, with the
# broken-off runs as errors; bad --shard values exit 2. Criterion verdicts are not judged here
# (exit 0 or 1 both pass): that is the scenario tests' job. Run from the repository root:
#   bash tests/cli/junit_schema.sh path/to/hil
set -u
hil="$1"
xsd=tests/cli/junit_schema.xsd
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; fi; }
if ! command -v xmllint >/dev/null 2>&1; then
  echo "FAIL: xmllint is not installed (Debian package libxml2-utils; scripts/deps.sh installs it)"
  exit 1
fi
xpath() { xmllint --xpath "$1" "$2" 2>/dev/null; }
a=scenarios/ci/avatar-init-fade.yaml
b=scenarios/ci/hands-follow-gloves.yaml

# The schema itself must be able to reject: a suite with two `completed` cases.
cat >"$tmp/dup.xml" <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="hil" tests="2" failures="0" errors="0" time="0"><testsuite name="s" tests="2" failures="0" errors="0" skipped="0" time="0"><testcase classname="s" name="completed" time="0"/><testcase classname="s" name="completed" time="0"/></testsuite></testsuites>
XML
check "the schema rejects a duplicate testcase name" '! xmllint --noout --schema "$xsd" "$tmp/dup.xml" 2>/dev/null'

# ---- a complete run -----------------------------------------------------------------------
"$hil" run "$a" "$b" --junit "$tmp/out/j.xml" --json "$tmp/out/j.json" >"$tmp/stdout" 2>"$tmp/stderr"; rc=$?
check "complete run exits 0 or 1 (rc $rc)" '[ $rc -eq 0 ] || [ $rc -eq 1 ]'
check "JUnit file validates against the schema" 'xmllint --noout --schema "$xsd" "$tmp/out/j.xml" 2>"$tmp/xmllint"'
check "one suite per scenario" '[ "$(xpath "count(/testsuites/testsuite)" "$tmp/out/j.xml")" = 2 ]'
check "suites named after the scenarios, in order" \
  '[ "$(xpath "string(/testsuites/testsuite[1]/@name)" "$tmp/out/j.xml")" = avatar-init-fade ] &&
   [ "$(xpath "string(/testsuites/testsuite[2]/@name)" "$tmp/out/j.xml")" = hands-follow-gloves ]'
check "file property is the path given" \
  '[ "$(xpath "string(/testsuites/testsuite[1]/properties/property[@name=\"file\"]/@value)" "$tmp/out/j.xml")" = "$a" ]'
for i in 1 2; do
  s="/testsuites/testsuite[$i]"
  check "suite $i: tests = number of testcases" \
    '[ "$(xpath "string($s/@tests)" "$tmp/out/j.xml")" = "$(xpath "count($s/testcase)" "$tmp/out/j.xml")" ]'
  check "suite $i: failures = number of failure elements" \
    '[ "$(xpath "string($s/@failures)" "$tmp/out/j.xml")" = "$(xpath "count($s/testcase/failure)" "$tmp/out/j.xml")" ]'
  check "suite $i: the last case is a passing completed case" \
    '[ "$(xpath "string($s/testcase[last()]/@name)" "$tmp/out/j.xml")" = completed ] &&
     [ "$(xpath "count($s/testcase[last()]/*)" "$tmp/out/j.xml")" = 0 ]'
  check "suite $i: every failure message reads expected ..., actual ..." \
    '[ "$(xpath "count($s/testcase/failure[not(starts-with(@message, \"expected \")) or not(contains(@message, \", actual \"))])" "$tmp/out/j.xml")" = 0 ]'
done
check "no leftover temporary files" '[ "$(ls "$tmp/out")" = "$(printf "j.json\nj.xml")" ]'
if command -v node >/dev/null 2>&1; then
  check "JSON parses and matches the JUnit file" \
    '[ "$(node -e "const r = JSON.parse(require(\"fs\").readFileSync(process.argv[1], \"utf8\"));
         process.stdout.write(r.scenarios.map(s => s.name + \":\" + s.criteria.length).join(\" \"))" "$tmp/out/j.json")" = \
       "avatar-init-fade:$(( $(xpath "count(/testsuites/testsuite[1]/testcase)" "$tmp/out/j.xml") - 1 )) hands-follow-gloves:$(( $(xpath "count(/testsuites/testsuite[2]/testcase)" "$tmp/out/j.xml") - 1 ))" ]'
fi

# ---- interrupted runs -------------------------------------------------------------------------
# Signal only once a run has started (its recording exists): a signal during validation ends
# hil before anything ran, as it should, and would make this test flaky.
interrupt() {  # interrupt SIGNAL NAME ARGS...: runs hil in the background and signals it
  local sig=$1 name=$2
  shift 2
  rm -rf "$tmp/rec"
  "$hil" run "$@" --record "$tmp/rec" --junit "$tmp/$name.xml" --json "$tmp/$name.json" \
    >"$tmp/$name.out" 2>&1 &
  local pid=$! n=0
  while [ -z "$(ls "$tmp/rec" 2>/dev/null)" ] && [ $n -lt 200 ]; do sleep 0.05; n=$((n + 1)); done
  kill -s "$sig" "$pid"
  wait "$pid"
}
# A non-interactive shell starts background jobs with SIGINT ignored (hil rightly keeps it
# so); job control gives the job its own process group and SIGINT back.
set -m
interrupt INT int1 "$a" "$b" --jobs 1; rc=$?
set +m
check "SIGINT, jobs 1: exit 1 (rc $rc)" '[ $rc -eq 1 ]'
check "SIGINT, jobs 1: JUnit written and valid" 'xmllint --noout --schema "$xsd" "$tmp/int1.xml" 2>/dev/null'
check "SIGINT, jobs 1: both scenarios reported" '[ "$(xpath "count(/testsuites/testsuite)" "$tmp/int1.xml")" = 2 ]'
check "SIGINT, jobs 1: the first run broke off (completed is an error)" \
  '[ "$(xpath "count(/testsuites/testsuite[1]/testcase[@name=\"completed\"]/error)" "$tmp/int1.xml")" = 1 ]'
check "SIGINT, jobs 1: the second was not run" \
  '[ "$(xpath "string(/testsuites/testsuite[2]/testcase[@name=\"completed\"]/error/@message)" "$tmp/int1.xml")" = "not run: interrupted by SIGINT" ]'

interrupt TERM term2 "$a" "$b" --jobs 2; rc=$?
check "SIGTERM, jobs 2: exit 1 (rc $rc)" '[ $rc -eq 1 ]'
check "SIGTERM, jobs 2: JUnit written and valid" 'xmllint --noout --schema "$xsd" "$tmp/term2.xml" 2>/dev/null'
check "SIGTERM, jobs 2: a broken-off run is an error" \
  '[ "$(xpath "count(//testcase[@name=\"completed\"]/error)" "$tmp/term2.xml")" -ge 1 ]'
check "SIGTERM, jobs 2: errors attribute counts them" \
  '[ "$(xpath "string(/testsuites/@errors)" "$tmp/term2.xml")" = "$(xpath "count(//testcase/error)" "$tmp/term2.xml")" ]'

# ---- --shard ------------------------------------------------------------------------------
for bad in 0/2 3/2 1/0 x 1/2/3; do
  err=$("$hil" run "$a" --shard "$bad" 2>&1 >/dev/null); rc=$?
  check "--shard $bad: exit 2 (rc $rc)" '[ $rc -eq 2 ]'
  check "--shard $bad: the message names it" 'grep -qF "invalid shard '"'"'$bad'"'"'" <<<"$err"'
done

exit $fail
