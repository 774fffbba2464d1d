#!/usr/bin/env bash
# `hil emulate` in one process, `hil bench` in another, over the real wires (loopback UDP, a
# pseudo-terminal, a Unix SOCK_SEQPACKET socket): the rehearsal of benching the real devices
# that the README describes. Checks:
#   - one emulator process serves hexe://127.0.0.1:0 (an ephemeral port, printed), svh:// (a
#     pty, printed) and smp+unix://PATH at once, and prints one line per device;
#   - hexe: the bench's figures are what the emulator's world and options imply (below);
#   - svh, smp+unix: the real drivers home / reference and move every channel of the simulated
#     hands, with the currents the simulated hand's friction model implies (below);
#   - SIGTERM and SIGINT stop the emulator with exit 0 within 5 s, and its socket file is gone;
#   - an address off loopback, a malformed URI, a scheme without an emulator, a file in the
#     way, a live socket or a taken port: exit 2 naming the URI and the part that is wrong, and
#     nothing left behind.
# Every process runs under `timeout`; everything stays on loopback.
source "$(dirname "$0")/lib/harness.bash" "$@"

urdf=fixtures/urdf/panda_ft_hand.urdf
emu_pid=""
cleanup() { [ -n "$emu_pid" ] && kill -KILL "$emu_pid" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT

# start_emulator OUT ERR ARGS...: starts `hil emulate ARGS` in the background (pid in emu_pid)
# and waits up to 20 s for its "serving" line; 1 if it never came.
start_emulator() {
  local out="$1" err="$2"
  shift 2
  timeout 600 "$hil" emulate "$@" >"$out" 2>"$err" &
  emu_pid=$!
  for _ in $(seq 200); do
    grep -q "serving" "$err" 2>/dev/null && return 0
    kill -0 "$emu_pid" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}

# stop_emulator SIGNAL: sends it, waits up to 5 s; sets stop_rc (124: still running, killed).
stop_emulator() {
  kill "-$1" "$emu_pid"
  for _ in $(seq 50); do
    kill -0 "$emu_pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$emu_pid" 2>/dev/null; then
    kill -KILL "$emu_pid"
    wait "$emu_pid" 2>/dev/null
    stop_rc=124
  else
    wait "$emu_pid"
    stop_rc=$?
  fi
  emu_pid=""
}

# ---- one process, three devices -------------------------------------------------------------
# F/T options: bias (1, -2, 0.5 N; 0.1, 0, -0.05 Nm), noise 0.1 N / 0.005 Nm per axis.
sock="$tmp/sih.sock"
start_emulator "$tmp/emu.out" "$tmp/emu.err" --ft-bias 1 -2 0.5 0.1 0 -0.05 \
  --ft-noise 0.1 0.005 --seed 7 hexe://127.0.0.1:0 svh:// "smp+unix://$sock"
rc=$?
check "emulator starts and says it serves" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || cat "$tmp/emu.err"
cat "$tmp/emu.out"
check "three device lines" '[ "$(wc -l <"$tmp/emu.out")" -eq 3 ]'
port=$(sed -n 's/^hexe: 127\.0\.0\.1:\([0-9][0-9]*\)$/\1/p' "$tmp/emu.out")
pty=$(sed -n 's/^svh: \(\/dev\/pts\/[0-9][0-9]*\)$/\1/p' "$tmp/emu.out")
check "hexe line names 127.0.0.1 and a port" '[ -n "$port" ] && [ "$port" -gt 0 ]'
check "svh line names a pty" '[ -n "$pty" ] && [ -c "$pty" ]'
check "smp+unix line names the socket" 'grep -qx "smp+unix: $sock" "$tmp/emu.out"'
check "the socket file is a socket" '[ -S "$sock" ]'

# ---- hexe: 3 s of the sensor on the braked Panda ----------------------------------------------
# What is beyond the sensor frame of panda_ft_hand.urdf is hand_base (its mass read from the
# URDF below: 1 kg), with its centre of mass on the sensor's z axis (0 0 0.06). In the ready pose
# {0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4} the flange's z, and so the sensor's (rpy 0 from the
# flange), points straight down, so the hand's weight pulls along +z of S: S_F = (0, 0, m g) with
# g = 9.81 and no moment (the centre of mass is on the line of the force). The sensor adds the
# bias and white noise per sample after its filter: per-axis mean = bias + (0, 0, m g, 0, 0, 0),
# std = the noise. Samples: ~1500 (500 Hz, 3 s; at least 1000 even if polls miss some), so the
# mean is within 6 standard errors (6 x 0.1 / sqrt(1000) = 0.019 N, 0.00095 Nm; plus 1 mN for
# the brakes' creep) and the sample std within 15 % (relative standard error 1/sqrt(2n) < 2.3 %).
mass=$(awk '/<link name="hand_base">/ { f = 1 } f && /<mass/ { match($0, /value="[^"]*"/);
  print substr($0, RSTART + 7, RLENGTH - 8); exit }' "$urdf")
check "hand_base mass read from the URDF" '[ -n "$mass" ]'
fz=$(awk -v m="$mass" 'BEGIN { printf "%.6f", 0.5 + m * 9.81 }')
timeout 60 "$hil" bench --duration 3 "hexe://127.0.0.1:$port" >"$tmp/ft" 2>"$tmp/ft.err"
rc=$?
check "bench hexe against the emulator exits 0" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || cat "$tmp/ft" "$tmp/ft.err"
awk '$1 == "rate_hz" { exit !($2 > 475 && $2 < 525) }' "$tmp/ft" ||
  { echo "FAIL: rate not 500 Hz +- 5 %: $(grep '^rate_hz' "$tmp/ft")"; fail=1; }
awk '$1 == "samples" { exit !($2 >= 1000) }' "$tmp/ft" ||
  { echo "FAIL: fewer than 1000 samples: $(grep '^samples' "$tmp/ft")"; fail=1; }
check_axis() {  # name want_mean want_std mean_tol
  local line
  line=$(awk -v a="$1" '$1 == "axis" && $2 == a' "$tmp/ft")
  echo "$line" | awk -v m="$2" -v s="$3" -v t="$4" '{
    exit !(($4 - m < t && m - $4 < t) && ($6 > 0.85 * s && $6 < 1.15 * s)) }' ||
    { echo "FAIL: axis $1: '$line' not mean $2 +- $4, std $3 +- 15 %"; fail=1; }
}
check_axis Fx 1 0.1 0.02
check_axis Fy -2 0.1 0.02
check_axis Fz "$fz" 0.1 0.02
check_axis Tx 0.1 0.005 0.001
check_axis Ty 0 0.005 0.001
check_axis Tz -0.05 0.005 0.001
check "hexe counters: nothing lost or malformed" \
  'grep -q "^counters received [0-9]* gaps 0 lost 0 stale 0 malformed 0 status_errors 0$" "$tmp/ft"'

# ---- hands: the simulated hand's free-motion current ----------------------------------------
# SimHand (drivers/sim/sim_hand.hpp): in free air a channel's current is its gear friction,
# i_coulomb + i_viscous |dq| / dq_max = 0.03 + 0.05 |dq| / dq_max A (defaults), plus 0.002 A of
# white noise; a long move runs at the speed limit, so the peak is 0.08 A plus the noise's
# extremes over a few thousand 1 ms cycles (< 5 sigma = 0.01 A; the SVH reports whole mA), and
# the mean while moving lies between the Coulomb part and that peak. Far below every homing
# threshold (>= 0.2 A), so the SVH's homing stops only at the emulated hard stop.
check_hand() {  # file channels
  local n
  n=$(grep -c '^channel [0-9]' "$1")
  [ "$n" -eq "$2" ] || { echo "FAIL: $1: $n channel lines, want $2"; fail=1; }
  awk '/^channel [0-9]/ {
    reached = $9; err = $13; peak = $15; mean = $17
    if (reached != "3/3") { print "not all moves reached: " $0; bad = 1 }
    if (err > 0.001) { print "final error above 1e-3 rad: " $0; bad = 1 }
    if (peak < 0.075 || peak > 0.092) { print "peak current not 0.08 A + noise: " $0; bad = 1 }
    if (mean < 0.03 || mean > 0.085) { print "mean current outside 0.03 .. 0.085 A: " $0; bad = 1 }
  } END { exit bad }' "$1" || { echo "FAIL: $1: channel figures"; fail=1; }
  grep -q "^result ok" "$1" && return
  # Every move reached, but some cycles were not Ok: that is the driver saying the hand fell
  # silent, which is right if the emulator itself was held up (a loaded CI machine descheduled
  # it for 150 ms once). Whether it was is known when it stops and prints its skipped steps, so
  # the verdict waits for that; an emulator that kept time makes this a failure.
  if grep -q "non-Ok cycles during the run" "$1.err"; then
    not_ok_pending="$not_ok_pending $1"
  else
    echo "FAIL: $1: result not ok"; fail=1
  fi
}
not_ok_pending=""
timeout 120 "$hil" bench "svh://$pty" >"$tmp/svh" 2>"$tmp/svh.err"
rc=$?
check "bench svh over the printed pty exits 0" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || cat "$tmp/svh" "$tmp/svh.err"
check_hand "$tmp/svh" 9
# Homing drives each of the 9 channels to its hard stop and back to idle, one at a time,
# against the driver's 10 s per channel.
awk '$1 == "homed_s" { exit !($2 > 0 && $2 < 90) }' "$tmp/svh" ||
  { echo "FAIL: svh homing time: $(grep '^homed_s' "$tmp/svh")"; fail=1; }

timeout 120 "$hil" bench "smp+unix://$sock?module=12" >"$tmp/smp" 2>"$tmp/smp.err"
rc=$?
check "bench smp+unix over the socket exits 0" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || cat "$tmp/smp" "$tmp/smp.err"
check_hand "$tmp/smp" 5
check "smp bench names modules 12..16" 'grep -q "modules 12..16" "$tmp/smp"'
# A second host later gets a fresh connection to the same modules.
timeout 120 "$hil" bench "smp+unix://$sock?module=12" >"$tmp/smp2" 2>"$tmp/smp2.err"
rc=$?
check "a second smp+unix bench exits 0" '[ $rc -eq 0 ]'

# A port the emulator holds cannot be served twice.
timeout 20 "$hil" emulate "hexe://127.0.0.1:$port" >/dev/null 2>"$tmp/taken.err"
rc=$?
check "a taken port: exit 2" '[ $rc -eq 2 ]'
check "a taken port: the message names the URI and the bind" \
  'grep -q "hexe://127.0.0.1:$port.*cannot bind 127.0.0.1:$port" "$tmp/taken.err"'
# A socket the emulator listens on is not taken over.
timeout 20 "$hil" emulate "smp+unix://$sock" >/dev/null 2>"$tmp/live.err"
rc=$?
check "a live socket: exit 2" '[ $rc -eq 2 ]'
check "a live socket: says another process listens" 'grep -q "another process listens" "$tmp/live.err"'

stop_emulator TERM
check "SIGTERM: exit 0 within 5 s" '[ $stop_rc -eq 0 ]'
cat "$tmp/emu.err"  # the loop's lateness and each device's figures
check "SIGTERM: says so with the loop's figures" \
  'grep -q "stopped by SIGTERM after .* steps, wake-up late p99" "$tmp/emu.err"'
check "SIGTERM: the socket file is removed" '[ ! -e "$sock" ]'
if [ -n "$not_ok_pending" ]; then
  skipped=$(sed -n 's/.* \([0-9][0-9]*\) steps skipped$/\1/p' "$tmp/emu.err")
  if [ "${skipped:-0}" -gt 0 ]; then
    echo "note:$not_ok_pending: non-Ok cycles while the emulator skipped $skipped steps (held up)"
  else
    echo "FAIL:$not_ok_pending: non-Ok cycles although the emulator kept time"; fail=1
  fi
fi

# ---- another loopback address, SIGINT, a stale socket ------------------------------------------
python3 -c "import socket, sys; socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET).bind(sys.argv[1])" \
  "$tmp/stale.sock"
check "a stale socket file exists" '[ -S "$tmp/stale.sock" ]'
start_emulator "$tmp/emu2.out" "$tmp/emu2.err" netft://127.0.0.2:0 "smp+unix://$tmp/stale.sock?module=20"
rc=$?
check "netft on 127.0.0.2 and the stale socket: serving" '[ $rc -eq 0 ]'
port2=$(sed -n 's/^netft: 127\.0\.0\.2:\([0-9][0-9]*\)$/\1/p' "$tmp/emu2.out")
check "netft line names 127.0.0.2" '[ -n "$port2" ]'
timeout 30 "$hil" bench --duration 1 "netft://127.0.0.2:$port2" >"$tmp/netft" 2>"$tmp/netft.err"
rc=$?
check "bench netft at 127.0.0.2 exits 0" '[ $rc -eq 0 ]'
# The default noise (SimFtSensor's: 0.05 N) with no bias: Fz = m g alone.
check_ft_default() {
  awk -v fz="$(awk -v m="$mass" 'BEGIN { print m * 9.81 }')" '$1 == "axis" && $2 == "Fz" {
    exit !($4 - fz < 0.03 && fz - $4 < 0.03 && $6 > 0.0425 && $6 < 0.0575) }' "$tmp/netft"
}
check "netft default: Fz = m g, std 0.05 N" check_ft_default
stop_emulator INT
check "SIGINT: exit 0 within 5 s" '[ $stop_rc -eq 0 ]'
check "SIGINT: says so" 'grep -q "stopped by SIGINT" "$tmp/emu2.err"'
check "SIGINT: the socket file is removed" '[ ! -e "$tmp/stale.sock" ]'

# ---- a world file: the avatar's right arm of fixtures/worlds/bimanual.yaml ------------------------
# Beyond its sensor frame is right_hand_base (mass read from avatar.urdf: 1.3 kg), whatever the
# pose: the mean force's norm is m g, and the moment of a weight about S is perpendicular to it
# (M = r x F): F . M = 0. Noise: the default 0.05 N, ~400 samples: 6 standard errors of a norm
# 0.015 N; F . M within 12.75 N x 6 x 0.002 / 20 Nm + 1.3 Nm x 6 x 0.05 / 20 N = 0.03 N Nm.
start_emulator "$tmp/emu3.out" "$tmp/emu3.err" --world fixtures/worlds/bimanual.yaml \
  --arm avatar/right_panda_link0 hexe://127.0.0.1:0
rc=$?
check "--world --arm: serving" '[ $rc -eq 0 ]'
port3=$(sed -n 's/^hexe: 127\.0\.0\.1:\([0-9][0-9]*\)$/\1/p' "$tmp/emu3.out")
timeout 30 "$hil" bench --duration 1 "hexe://127.0.0.1:$port3" >"$tmp/world" 2>"$tmp/world.err"
rc=$?
check "bench hexe on the avatar's arm exits 0" '[ $rc -eq 0 ]'
mass3=$(awk '/<link name="right_hand_base">/ { f = 1 } f && /<mass/ { match($0, /value="[^"]*"/);
  print substr($0, RSTART + 7, RLENGTH - 8); exit }' fixtures/urdf/avatar.urdf)
awk -v m="$mass3" '$1 == "axis" { v[$2] = $4 } END {
  f = sqrt(v["Fx"]^2 + v["Fy"]^2 + v["Fz"]^2); d = v["Fx"]*v["Tx"] + v["Fy"]*v["Ty"] + v["Fz"]*v["Tz"]
  ok = (f - m * 9.81 < 0.015 && m * 9.81 - f < 0.015 && d < 0.03 && d > -0.03)
  if (!ok) printf "|F| %.4f N (want %.4f), F.M %.4f\n", f, m * 9.81, d; exit !ok }' "$tmp/world" ||
  { echo "FAIL: the avatar hand's weight: $(grep '^axis' "$tmp/world" | tr '\n' ';')"; fail=1; }
stop_emulator TERM
check "--world: SIGTERM exit 0" '[ $stop_rc -eq 0 ]'

# ---- the Panda over FCI protocol 5 ----------------------------------------------------------------
# A client written here from the protocol page (it cannot replace libfranka): Connect, 100 states
# one millisecond apart (message_id + 1 each), then a joint position motion of joint 1 by
# +0.05 rad (cosine, 1 s) tracked by the internal joint impedance controller: the arm leaves its
# brakes and ends within 2e-3 rad of the target; the second Move response is 0 (success).
start_emulator "$tmp/emu4.out" "$tmp/emu4.err" fci://127.0.17.2
rc=$?
check "fci://127.0.17.2: serving" '[ $rc -eq 0 ]'
check "fci line names the address, port 1337 and the UDP port" \
  'grep -Eqx "fci: 127\.0\.17\.2:1337 \(UDP port [0-9]+\)" "$tmp/emu4.out"'
timeout 60 python3 - >"$tmp/fci" 2>&1 <<'PY'
import math, socket, struct
tcp = socket.create_connection(("127.0.17.2", 1337), timeout=5)
udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
udp.bind(("127.0.0.1", 0))
udp.settimeout(2)
def recv_exact(n):
    b = b""
    while len(b) < n:
        chunk = tcp.recv(n - len(b))
        assert chunk, "connection closed"
        b += chunk
    return b
def response():
    command, cid, size = struct.unpack("<III", recv_exact(12))
    return command, cid, recv_exact(size - 12)
tcp.sendall(struct.pack("<IIIHH", 0, 1, 16, 5, udp.getsockname()[1]))
command, cid, payload = response()
assert (command, cid, payload[0], struct.unpack("<H", payload[1:3])[0]) == (0, 1, 0, 5), payload
def state():
    data, server = udp.recvfrom(4096)
    assert len(data) == 2373, len(data)
    return data, server
ids = [struct.unpack_from("<Q", state()[0], 0)[0] for _ in range(100)]
assert all(b - a == 1 for a, b in zip(ids, ids[1:])), ids
q = lambda s: struct.unpack_from("<7d", s, 1184)
tcp.sendall(struct.pack("<IIIII6d", 1, 2, 68, 0, 0, 10, 3.12, 2 * math.pi, 10, 3.12, 2 * math.pi))
assert response()[2][0] == 1  # motion started
while True:
    s, server = state()
    if s[2364] == 2 and s[2280] == 1 and s[2281] == 0:
        break
q0, t0 = q(s), struct.unpack_from("<Q", s, 0)[0]
while s[2280] != 0:
    t = (struct.unpack_from("<Q", s, 0)[0] - t0) * 1e-3
    f = 1.0 if t >= 1 else 0.5 * (1 - math.cos(math.pi * t))
    q_c = (q0[0] + 0.05 * f,) + q0[1:]
    cmd = struct.pack("<Q7d7d16d6d2d??7d", struct.unpack_from("<Q", s, 0)[0], *q_c, *[0] * 7,
                      *[0] * 16, *[0] * 6, 0, 0, False, t >= 1.3, *[0] * 7)
    assert len(cmd) == 370
    udp.sendto(cmd, server)
    s, server = state()
    assert s[2364] == 2 or s[2280] == 0, "robot mode %d" % s[2364]
command, cid, payload = response()
assert (command, cid, payload[0]) == (1, 2, 0), (command, cid, payload)
print("joint 1 moved %.6f rad" % (q(s)[0] - q0[0]))
assert abs(q(s)[0] - q0[0] - 0.05) < 2e-3
PY
rc=$?
cat "$tmp/fci"
check "fci: connect, the 1 kHz stream and a joint motion to its target" '[ $rc -eq 0 ]'
stop_emulator TERM
check "fci: SIGTERM exit 0" '[ $stop_rc -eq 0 ]'
check "fci: the summary counts the client and its motion" \
  'grep -q "fci: 127.0.17.2:1337.*: 1 connections .* 1 motions" "$tmp/emu4.err"'

# ---- bad input: exit 2, the URI and the part named, nothing left behind ---------------------------
expect2() {  # pattern args...
  local pattern="$1"
  shift
  timeout 20 "$hil" emulate "$@" >/dev/null 2>"$tmp/err"
  local rc=$?
  [ $rc -eq 2 ] || { echo "FAIL: emulate $* exited $rc, want 2"; fail=1; }
  grep -q -- "$pattern" "$tmp/err" || { echo "FAIL: emulate $*: message lacks '$pattern'"; cat "$tmp/err"; fail=1; }
}
expect2 "'hexe://10.1.2.3:49152': host '10.1.2.3' is not an IPv4 loopback address" hexe://10.1.2.3:49152
expect2 "host 'localhost' is not an IPv4 loopback address" hexe://localhost
expect2 "port '70000'" hexe://127.0.0.1:70000
expect2 "unknown query key 'speed'" "hexe://127.0.0.1:0?speed=3"
expect2 "'fci://10.0.0.2': host '10.0.0.2' is not an IPv4 loopback address" fci://10.0.0.2
expect2 "scheme 'senseglove': no standalone emulator" senseglove://right
expect2 "scheme 'smp+can': no standalone emulator .*smp+unix://" "smp+can://can0?module=12"
expect2 "scheme 'foo' is not a device's" foo://bar
expect2 "path '/dev/ttyUSB0': write svh:// alone" svh:///dev/ttyUSB0
expect2 "host 'relative.sock'" smp+unix://relative.sock
expect2 "module must be an id" "smp+unix://$tmp/m.sock?module=0"
echo data >"$tmp/file"
expect2 "path '$tmp/file' exists and is not a socket" "smp+unix://$tmp/file"
check "a file in the way is left alone" '[ "$(cat "$tmp/file")" = data ]'
expect2 "cannot listen there" "smp+unix://$tmp/no/such/dir.sock"
# The second URI is bad: nothing is served, the first one's socket file does not stay.
expect2 "10.0.0.1" "smp+unix://$tmp/first.sock" hexe://10.0.0.1
check "a refused set leaves no socket file" '[ ! -e "$tmp/first.sock" ]'
expect2 "none.urdf: cannot open URDF" --urdf "$tmp/none.urdf" svh://
expect2 "exclude each other" --urdf "$urdf" --world fixtures/worlds/bimanual.yaml svh://
expect2 "no arm with base link 'nosuch_link0'" --world fixtures/worlds/bimanual.yaml --arm nosuch_link0 svh://

# And the driver side: nobody listening at the path.
timeout 20 "$hil" bench "smp+unix://$tmp/nobody.sock?module=12" >/dev/null 2>"$tmp/err"
rc=$?
check "bench smp+unix with nobody there: exit 2" '[ $rc -eq 2 ]'
check "bench smp+unix with nobody there: says connect and the path" \
  'grep -q "connect to the Unix socket .$tmp/nobody.sock" "$tmp/err"'
exit $fail
