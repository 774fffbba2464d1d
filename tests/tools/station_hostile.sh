#!/usr/bin/env bash
# A hostile party between and beside two `hil station` processes (tests/tools/
# link_hostile_relay.cpp): the operator sends to the relay, which relays to the avatar and
# back, reorders ten datagrams per direction and, from an address of its own, sends each
# station ten forged (another key), replayed (captured in the first second), truncated,
# oversized and wrong-version datagrams. Each station must count exactly what it was sent,
# each under its cause (its JSON figures), accept none of it (malformed 0; the replays from
# another address do not redirect the avatar's answers, or the operator would starve), and its
# criteria still pass (tests/data/station/hostile.yaml). About 12 s of wall time.
source "$(dirname "$0")/../cli/lib/harness.bash" "$@"
relay="$2"
dir=$tmp
"$hil" keygen "$dir/k.key" >/dev/null
file=tests/data/station/hostile.yaml

"$hil" station avatar "$file" --listen 127.0.0.1:0 --key "$dir/k.key" --duration 9 \
  --json "$dir/av.json" >"$dir/av.out" 2>"$dir/av.err" &
pids+=($!); av=$!
port=$(listening_port "$dir/av.err")
check "the avatar station says where it listens" '[ -n "$port" ]'
"$relay" "$port" 8 "$dir/counts" >"$dir/relay.out" 2>&1 &
pids+=($!); rl=$!
relay_port=""
for _ in $(seq 100); do
  relay_port=$(sed -n 's/relay on 127.0.0.1:\([0-9]*\)/\1/p' "$dir/relay.out" | head -1)
  [ -n "$relay_port" ] && break
  sleep 0.05
done
"$hil" station operator "$file" --peer "127.0.0.1:$relay_port" --key "$dir/k.key" --duration 9 \
  --json "$dir/op.json" >"$dir/op.out" 2>"$dir/op.err"; rc_op=$?
wait "$av"; rc_av=$?
wait "$rl"
check "the operator station passes ($rc_op)" '[ $rc_op -eq 0 ]'
check "the avatar station passes ($rc_av)" '[ $rc_av -eq 0 ]'
python3 - "$dir/counts" "$dir/op.json" "$dir/av.json" <<'PY' || fail=1
import json, sys
sent = {}
for line in open(sys.argv[1]):
    who, what, n = line.split()
    sent[(who, what)] = int(n)
bad = 0
for who, path, rx in [("operator", sys.argv[2], "down"), ("avatar", sys.argv[3], "up")]:
    f = {x["name"]: x["value"] for x in json.load(open(path))["scenarios"][0]["figures"]}
    for cause in ["bad_tag", "replay", "truncated", "oversized", "wrong_version", "late"]:
        n = sent.get((who, cause), 0)
        got = f.get("udp_%s_%s" % (rx, cause))
        if n != 10 or got != n:
            print("FAIL: %s: %s sent %d, counted %s" % (who, cause, n, got)); bad = 1
    if f.get("udp_%s_malformed" % rx) != 0:
        print("FAIL: %s: malformed %s" % (who, f.get("udp_%s_malformed" % rx))); bad = 1
    if not f.get("udp_%s_received" % rx, 0) > 8000:
        print("FAIL: %s: only %s received" % (who, f.get("udp_%s_received" % rx))); bad = 1
sys.exit(bad)
PY
if [ $fail -ne 0 ]; then
  for f in op av relay; do echo "--- $f"; cat "$dir/$f.out" "$dir/$f.err" 2>/dev/null; done
  cat "$dir/counts"
fi
exit $fail
