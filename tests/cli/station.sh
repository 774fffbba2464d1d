#!/usr/bin/env bash
# `hil station`: bad input exits 2 naming the fault; then two station processes on loopback
# (tests/data/station/): the avatar process is killed (SIGKILL) mid-run and started again.
#   - the operator station renders no avatar wrench from 100 ms after the last avatar message
#     for the second after (its criterion, in its JSON), and takes the new avatar's messages
#     (more arrive than the first avatar alone could have sent);
#   - the new avatar fades in (hold/init only for 1.4 s of its 1.5 s fade), then teleoperates and tracks, and
#     holds its pose when the operator process ends (its criteria, in its JSON);
#   - link/up/latency and link/down/latency, from the endpoints' clock estimates, are at least
#     the injected 1 ms less the estimate's error bound (criteria of both files).
# About 17 s of wall time (13 s of operator run).
source "$(dirname "$0")/lib/harness.bash" "$@"
dir=$tmp
"$hil" keygen "$dir/k.key" >/dev/null
op=tests/data/station/operator.yaml
av=tests/data/station/avatar.yaml

# --- bad input ----------------------------------------------------------------------------
err=$("$hil" station pilot "$av" --listen 127.0.0.1:0 --key "$dir/k.key" 2>&1); rc=$?
check "an unknown role exits 2" '[ $rc -eq 2 ] && grep -q "operator or avatar" <<<"$err"'
err=$("$hil" station avatar "$av" --listen 127.0.0.1:0 --peer 127.0.0.1:9 --key "$dir/k.key" 2>&1)
rc=$?
check "--listen and --peer together exit 2" '[ $rc -eq 2 ] && grep -q "exactly one" <<<"$err"'
err=$("$hil" station avatar "$av" --key "$dir/k.key" 2>&1); rc=$?
check "neither --listen nor --peer exits 2" '[ $rc -eq 2 ]'
err=$("$hil" station operator "$op" --peer 10.0.0.1:9000 --key "$dir/k.key" 2>&1); rc=$?
check "a peer off loopback exits 2" '[ $rc -eq 2 ] && grep -q "10.0.0.1" <<<"$err"'
cp "$dir/k.key" "$dir/open.key"; chmod 644 "$dir/open.key"
err=$("$hil" station avatar "$av" --listen 127.0.0.1:0 --key "$dir/open.key" 2>&1); rc=$?
check "a key of mode 0644 exits 2" '[ $rc -eq 2 ] && grep -q "0644" <<<"$err"'
cat > "$dir/peer-real.yaml" <<YAML
scenario: peer-real
duration: 1.0
world: $PWD/fixtures/worlds/bimanual.yaml
stations:
  operator: {gloves: {right: "senseglove://right", left: sim}}
criteria: [{type: no_reflex, arm: all}]
YAML
err=$("$hil" station avatar "$dir/peer-real.yaml" --listen 127.0.0.1:0 --key "$dir/k.key" 2>&1)
rc=$?
check "a real device of the peer station exits 2, with its position" \
  '[ $rc -eq 2 ] && grep -q "peer-real.yaml:[0-9]*:[0-9]*: the operator station" <<<"$err"'

# --- two processes, the avatar killed and started again ---------------------------------------
"$hil" station avatar "$av" --listen 127.0.0.1:0 --key "$dir/k.key" --json "$dir/av1.json" \
  >"$dir/av1.out" 2>"$dir/av1.err" &
pids+=($!); av1=$!
port=$(listening_port "$dir/av1.err")
check "the avatar station says where it listens" '[ -n "$port" ]'
"$hil" station operator "$op" --peer "127.0.0.1:$port" --key "$dir/k.key" --duration 13 \
  --json "$dir/op.json" --record "$dir/rec" >"$dir/op.out" 2>"$dir/op.err" &
pids+=($!); opid=$!
sleep 4.5
kill -9 "$av1"
sleep 2
"$hil" station avatar "$av" --listen "127.0.0.1:$port" --key "$dir/k.key" --duration 9 \
  --json "$dir/av2.json" --record "$dir/rec" >"$dir/av2.out" 2>"$dir/av2.err" &
pids+=($!); av2=$!
wait "$opid"; rc_op=$?
wait "$av2"; rc_av=$?

passed() {  # passed FILE CRITERION: the criterion's verdict in a result JSON
  python3 - "$1" "$2" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
for s in doc["scenarios"]:
    for c in s["criteria"]:
        if c["id"] == sys.argv[2]:
            sys.exit(0 if c["passed"] else 1)
sys.exit(2)
PY
}
figure() {  # figure FILE NAME: a figure's value in a result JSON
  python3 - "$1" "$2" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
for s in doc["scenarios"]:
    for f in s["figures"]:
        if f["name"] == sys.argv[2]:
            print(int(f["value"])); sys.exit(0)
print(-1)
PY
}
check "the operator station exits 0 ($rc_op)" '[ $rc_op -eq 0 ]'
check "operator: no avatar wrench rendered from 100 ms after the kill (right)" \
  'passed "$dir/op.json" no-feedback-when-silent'
check "operator: ... nor on the left" 'passed "$dir/op.json" left-no-feedback-when-silent'
check "operator: link/down/latency from the clock estimate" 'passed "$dir/op.json" latency'
# Each avatar sends one message per side and ms: the first lived about 4.5 s, the second
# about 6.5 s of the operator's 13; without the second, fewer than 2 * 5000 arrive.
received=$(figure "$dir/op.json" udp_down_received)
check "operator: the restarted avatar's messages are taken ($received received)" \
  '[ "$received" -gt 14000 ]'
check "operator: its recording was written" '[ -s "$dir/rec/station-kill-operator.mcap" ]'
check "the restarted avatar station exits 0 ($rc_av)" '[ $rc_av -eq 0 ]'
for c in fades-in teleop tracks holds-when-silent right-holds latency; do
  check "restarted avatar: $c" 'passed "$dir/av2.json" $c'
done
check "the summary gives the link's counters" \
  'grep -q "up (received here): received [1-9][0-9]*, late [0-9]*, rejected: bad tag 0" "$dir/av2.out"'
check "the summary gives round trip and clock offset" \
  'grep -q "right: round trip [0-9.]* us .*clock offset" "$dir/av2.out"'
if [ $fail -ne 0 ]; then
  for f in op av1 av2; do echo "--- $f"; cat "$dir/$f.out" "$dir/$f.err"; done
fi
exit $fail
