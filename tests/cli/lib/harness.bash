# The common start of a CLI test (sourced, with the test's arguments): strict variables, the hil
# binary as $hil, a scratch folder $tmp removed on exit, and check NAME CONDITION, which prints
# FAIL: NAME and marks the test failed (exit $fail at the end) unless CONDITION holds. Processes
# a test starts in the background and adds to $pids are killed on exit too; listening_port FILE
# waits (5 s at most) for the `listening on 127.0.0.1:PORT` line a `hil station --listen` writes
# to its stderr FILE and prints PORT (nothing if it never came).
set -u
hil="$1"
fail=0
tmp=$(mktemp -d)
pids=()
harness_cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap harness_cleanup EXIT
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; fi; }
listening_port() {
  local p
  for _ in $(seq 100); do
    p=$(sed -n 's/.*listening on 127.0.0.1:\([0-9]*\).*/\1/p' "$1" | head -1)
    [ -n "$p" ] && { echo "$p"; return; }
    sleep 0.05
  done
}
