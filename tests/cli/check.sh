#!/usr/bin/env bash
# `hil check` and `hil signals`: exit codes (0 valid, 2 invalid or bad path), errors as
# file:line:column: message on stderr, one summary line on stdout. Run from the repository root:
#   bash tests/cli/check.sh path/to/hil
set -u
hil="$1"
data=tests/data/scenarios
fail=0
errf=$(mktemp)
trap 'rm -f "$errf"' EXIT
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; fi; }

out=$("$hil" check "$data/good" 2>"$errf"); rc=$?; err=$(cat "$errf")
check "valid folder exits 0" '[ $rc -eq 0 ]'
check "valid folder prints no errors" '[ -z "$err" ]'
check "summary counts the files" 'grep -qx "hil check: 2 scenario files, 2 valid" <<<"$out"'

out=$("$hil" check "$data/bad/unknown-key.yaml" 2>"$errf"); rc=$?; err=$(cat "$errf")
check "invalid file exits 2" '[ $rc -eq 2 ]'
# `lose:` is on line 6, indented by two spaces: column 3.
check "error is file:line:column: message" \
  'grep -qx "$data/bad/unknown-key.yaml:6:3: link: unknown key '"'"'lose'"'"' (did you mean '"'"'loss'"'"'?); expected one of: latency, jitter, loss, reorder, up, down, transport" <<<"$err"'
check "summary names the invalid file count" 'grep -qx "hil check: 1 scenario file, 0 valid, 1 invalid (1 error)" <<<"$out"'

out=$("$hil" check "$data/bad/several.yaml" 2>"$errf"); rc=$?; err=$(cat "$errf")
check "several errors: exit 2" '[ $rc -eq 2 ]'
check "several errors: all three reported, in line order" \
  '[ "$(grep -oE "^[^ ]+:[0-9]+:[0-9]+:" <<<"$err" | tr "\n" " ")" = "$data/bad/several.yaml:2:11: $data/bad/several.yaml:3:8: $data/bad/several.yaml:5:46: " ]'

out=$("$hil" check "$data/bad/syntax.yaml" 2>"$errf"); rc=$?; err=$(cat "$errf")
check "YAML syntax error: exit 2 with a position" '[ $rc -eq 2 ] && grep -qE "^$data/bad/syntax.yaml:[0-9]+:[0-9]+: YAML syntax error" <<<"$err"'

out=$("$hil" check "$data/good" "$data/bad" 2>"$errf"); rc=$?
check "mixed folders: exit 2" '[ $rc -eq 2 ]'
check "mixed folders: summary" 'grep -qx "hil check: 5 scenario files, 2 valid, 3 invalid (5 errors)" <<<"$out"'

err=$("$hil" check "$data/does-not-exist.yaml" 2>&1 >/dev/null); rc=$?
check "missing path: exit 2" '[ $rc -eq 2 ]'
check "missing path is named" 'grep -q "does-not-exist.yaml: no such file or folder" <<<"$err"'

"$hil" check >/dev/null 2>&1; rc=$?
check "no path: exit 2" '[ $rc -eq 2 ]'

# The example scenarios of this repository are valid.
out=$("$hil" check scenarios 2>"$errf"); rc=$?; err=$(cat "$errf")
check "scenarios/ are valid (needs fixtures/worlds/bimanual.yaml)" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || echo "$err"

out=$("$hil" signals "$data/good/minimal.yaml"); rc=$?
check "signals exits 0" '[ $rc -eq 0 ]'
check "signals lists avatar/right/arm/q with its unit and rate" \
  'grep -qE "^avatar/right/arm/q +7 +rad +1000 Hz" <<<"$out"'
check "signals lists the controllers' terms (operator tau_lo, avatar state)" \
  'grep -qE "^operator/right/ctrl/tau_lo +7 +Nm +1000 Hz" <<<"$out" && grep -qE "^avatar/left/ctrl/state +1 +enum +1000 Hz" <<<"$out"'
names=$("$hil" signals --names "$data/good/minimal.yaml")
# 74 device, human and link signals (scenario_signals_test counts them) + ctrl: 9 per operator
# side (the 8 terms and the received avatar joints q_avatar), 5 per avatar side = 102.
check "signals --names: 102 names" '[ "$(wc -l <<<"$names")" -eq 102 ]'
check "signals --names: 28 controller signals" '[ "$(grep -c "/ctrl/" <<<"$names")" -eq 28 ]'
err=$("$hil" signals "$data/bad/unknown-key.yaml" 2>&1 >/dev/null); rc=$?
check "signals of an invalid file: exit 2 with the error" '[ $rc -eq 2 ] && grep -q ":6:3: " <<<"$err"'

rm -f "$errf"
exit $fail
