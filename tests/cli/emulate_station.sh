#!/usr/bin/env bash
# `hil emulate --world fixtures/worlds/bimanual.yaml --station avatar`: the avatar station's
# hardware in one process. Checks:
#   - one line per device, then one line "stations: {avatar: {...}}" naming what it serves:
#     the arms over FCI on 127.0.0.2 (right) and 127.0.0.3 (left), the wrist sensors over RDT on
#     those addresses (port 49152), the right hand on a pty that exists, the left hand on the
#     socket given (which exists);
#   - the left sensor is on the left arm: `hil bench hexe://127.0.0.3:49152` reads the weight of
#     what avatar.urdf has beyond the left sensor (left_hand_base, its mass read from the URDF):
#     |F| = m g within 6 standard errors of the default 0.05 N noise (~400 samples: 0.015 N);
#   - SIGTERM: exit 0, the socket file removed;
#   - refusals (exit 2, nothing served): --station without --world, with a URI, a station
#     that is not the avatar's.
# The fixed addresses (127.0.0.2/3, TCP 1337, UDP 49152): RUN_SERIAL in tests/CMakeLists.txt.
source "$(dirname "$0")/lib/harness.bash" "$@"

sock="$tmp/sih.sock"
timeout 120 "$hil" emulate --world fixtures/worlds/bimanual.yaml --station avatar \
  --smp-socket "$sock" >"$tmp/out" 2>"$tmp/err" &
emu_pid=$!
pids+=("$emu_pid")
for _ in $(seq 200); do
  grep -q "serving" "$tmp/err" 2>/dev/null && break
  kill -0 "$emu_pid" 2>/dev/null || break
  sleep 0.1
done
check "the station: serving" 'grep -q "serving 6 devices of the avatar station" "$tmp/err"'
cat "$tmp/out"
check "seven lines: six devices and the stations line" '[ "$(wc -l <"$tmp/out")" -eq 7 ]'
line=$(grep '^stations: ' "$tmp/out")
check "the arms" 'echo "$line" | grep -qF "arms: {right: \"fci://127.0.0.2\", left: \"fci://127.0.0.3\"}"'
check "the wrist sensors" \
  'echo "$line" | grep -qF "ft: {right: \"hexe://127.0.0.2:49152\", left: \"hexe://127.0.0.3:49152\"}"'
pty=$(echo "$line" | sed -n 's/.*right: "svh:\/\/\(\/dev\/pts\/[0-9]*\)".*/\1/p')
check "the right hand on a pty" '[ -n "$pty" ] && [ -c "$pty" ]'
check "the left hand on the socket" \
  'echo "$line" | grep -qF "left: \"smp+unix://$sock?module=12\"}}}" && [ -S "$sock" ]'
check "the FCI lines" 'grep -q "^fci: 127.0.0.2:1337 " "$tmp/out" && grep -q "^fci: 127.0.0.3:1337 " "$tmp/out"'

timeout 30 "$hil" bench --duration 1 "hexe://127.0.0.3:49152" >"$tmp/left" 2>"$tmp/left.err"
rc=$?
check "bench the left sensor: exit 0" '[ $rc -eq 0 ]'
mass=$(awk '/<link name="left_hand_base">/ { f = 1 } f && /<mass/ { match($0, /value="[^"]*"/);
  print substr($0, RSTART + 7, RLENGTH - 8); exit }' fixtures/urdf/avatar.urdf)
awk -v m="$mass" '$1 == "axis" { v[$2] = $4 } END {
  f = sqrt(v["Fx"]^2 + v["Fy"]^2 + v["Fz"]^2)
  ok = (f - m * 9.81 < 0.015 && m * 9.81 - f < 0.015)
  if (!ok) printf "|F| %.4f N (want %.4f)\n", f, m * 9.81; exit !ok }' "$tmp/left" ||
  { echo "FAIL: the left hand's weight: $(grep '^axis' "$tmp/left" | tr '\n' ';')"; fail=1; }

kill -TERM "$emu_pid"
for _ in $(seq 50); do kill -0 "$emu_pid" 2>/dev/null || break; sleep 0.1; done
wait "$emu_pid"
rc=$?
pids=()
check "SIGTERM: exit 0" '[ $rc -eq 0 ]'
check "SIGTERM: the socket file is removed" '[ ! -e "$sock" ]'

timeout 30 "$hil" emulate --station avatar >"$tmp/o" 2>"$tmp/e"
rc=$?
check "--station without --world: exit 2" '[ $rc -eq 2 ] && grep -q "needs a world file" "$tmp/e"'
timeout 30 "$hil" emulate --world fixtures/worlds/bimanual.yaml --station avatar hexe://127.0.0.1:0 \
  >"$tmp/o" 2>"$tmp/e"
rc=$?
check "--station with a URI: exit 2" '[ $rc -eq 2 ] && grep -q "give no URIs" "$tmp/e"'
timeout 30 "$hil" emulate --world fixtures/worlds/bimanual.yaml --station operator >"$tmp/o" 2>"$tmp/e"
rc=$?
check "--station operator: exit 2" '[ $rc -eq 2 ] && grep -q "only the avatar station" "$tmp/e"'
check "refusals serve nothing" '[ ! -s "$tmp/o" ]'
exit $fail
