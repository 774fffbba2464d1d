# The common start of a CLI test (sourced, with the test's arguments): strict variables, the hil
# binary as $hil, a scratch folder $tmp removed on exit, and check NAME CONDITION, which prints
# FAIL: NAME and marks the test failed (exit $fail at the end) unless CONDITION holds.
set -u
hil="$1"
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; fi; }
