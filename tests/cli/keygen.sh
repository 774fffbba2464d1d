#!/usr/bin/env bash
# `hil keygen FILE`: a 32-byte key with mode 0600 (whatever the umask); an existing file is
# refused with exit 2, named, and left as it was; `hil --help` lists the command.
set -u
hil="$1"
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; fi; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

out=$(umask 0022; "$hil" keygen "$dir/link.key" 2>&1); rc=$?
check "keygen exits 0" '[ $rc -eq 0 ]'
check "keygen names the file" 'grep -q "$dir/link.key" <<<"$out"'
check "the key has 32 bytes" '[ "$(stat -c %s "$dir/link.key")" = 32 ]'
check "the key has mode 0600" '[ "$(stat -c %a "$dir/link.key")" = 600 ]'
before=$(od -An -tx1 "$dir/link.key")

err=$("$hil" keygen "$dir/link.key" 2>&1 >/dev/null); rc=$?
check "an existing file exits 2" '[ $rc -eq 2 ]'
check "an existing file is named and said to exist" 'grep -q "$dir/link.key: exists" <<<"$err"'
check "an existing key is left as it was" '[ "$(od -An -tx1 "$dir/link.key")" = "$before" ]'

"$hil" keygen "$dir/second.key" >/dev/null 2>&1
check "two keys differ" '! cmp -s "$dir/link.key" "$dir/second.key"'

err=$("$hil" keygen "$dir/no-such-folder/k.key" 2>&1 >/dev/null); rc=$?
check "an impossible path exits 2" '[ $rc -eq 2 ]'
check "an impossible path says why" 'grep -q "cannot create" <<<"$err"'

err=$("$hil" keygen 2>&1 >/dev/null); rc=$?
check "keygen without a file exits 2" '[ $rc -eq 2 ]'

out=$("$hil" --help)
check "--help lists keygen" 'grep -q keygen <<<"$out"'
exit $fail
