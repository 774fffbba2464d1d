#!/usr/bin/env bash
# `hil --help` and `hil --version` work; unknown input exits 2 with a message.
set -u
hil="$1"
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; fi; }

out=$("$hil" --help); rc=$?
check "--help exits 0" '[ $rc -eq 0 ]'
check "--help names the inspect subcommand" 'grep -q inspect <<<"$out"'
out=$("$hil" --version); rc=$?
check "--version exits 0" '[ $rc -eq 0 ]'
check "--version prints 'hil <semver>'" 'grep -Eq "^hil [0-9]+\.[0-9]+\.[0-9]+$" <<<"$out"'
err=$("$hil" inspect --no-such-flag fixtures/urdf/panda.urdf 2>&1 >/dev/null); rc=$?
check "unknown flag exits 2" '[ $rc -eq 2 ]'
check "unknown flag is named" 'grep -q "no-such-flag" <<<"$err"'
err=$("$hil" inspect fixtures/urdf/does-not-exist.urdf 2>&1 >/dev/null); rc=$?
check "missing URDF exits 2" '[ $rc -eq 2 ]'
check "missing URDF is named" 'grep -q "does-not-exist.urdf" <<<"$err"'
exit $fail
