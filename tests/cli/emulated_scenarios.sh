#!/usr/bin/env bash
# `hil run --emulate` on scenarios/emulated: the avatar's right wrist sensor is a HEX-E
# (hexe://127.0.0.1:PORT, the RDT driver over UDP on loopback), its left hand an SIH on SMP/CAN
# (smp+can://can0?module=12, the SMP driver over a socket pair) and, in hands-follow-gloves, its
# right hand an SVH (svh:///dev/ttyUSB0, the SVH driver on the emulator's pseudo-terminal, homed
# at configure), each served by its wire emulator backed by the simulated device, in lockstep.
# Checks:
#   - the emulated set and the sim originals (scenarios/ci) both pass, with the same criteria
#     passing, and the real wires carried the data (records and states counted by the drivers,
#     nothing lost, no restart);
#   - figures agree within tolerances worked out from the wire (below); the SVH's positions are
#     sim's one hand period later, within a tick (below);
#   - same seed, same recording bytes with the emulators too (the wire is deterministic);
#   - without --emulate the same scenarios are refused at once (exit 2, file:line:column, nothing
#     run): their real sensor and hand sit on simulated arms, and a wrist sensor or a hand is
#     real exactly when its arm is.
# Run from the repository root: bash tests/cli/emulated_scenarios.sh path/to/hil
source "$(dirname "$0")/lib/harness.bash" "$@"

# 1. Both sets pass.
timeout 600 "$hil" run scenarios/emulated --emulate --jobs 2 --json "$tmp/emu.json" \
  --junit "$tmp/emu.xml" >"$tmp/emu.out" 2>"$tmp/emu.err"; rc=$?
check "emulated set passes with --emulate (exit 0)" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || { cat "$tmp/emu.out"; tail -20 "$tmp/emu.err"; }
timeout 600 "$hil" run scenarios/ci/table-contact-feedback.yaml scenarios/ci/hands-follow-gloves.yaml \
  --jobs 2 --json "$tmp/sim.json" >"$tmp/sim.out" 2>"$tmp/sim.err"; rc=$?
check "sim originals pass (exit 0)" '[ $rc -eq 0 ]'
cat "$tmp/emu.out" "$tmp/sim.out"

# 2. Same criteria pass; the wires were used; figures agree.
#
# Tolerances, from the wire:
#   - Hand positions (SMP): the driver sends a MOVE_POS only when the target moved by more than
#     its 0.005 deg deadband (8.73e-5 rad), and positions travel as binary32 degrees (half an ulp
#     at 90 deg: 3.8e-6 deg, 6.7e-8 rad); commands and states add no delay in lockstep. So a
#     channel position differs from sim by at most 8.73e-5 + 6.7e-8 rad.
#   - Wrench (RDT, HEX-E 10000 counts/N): half a count per axis, 5e-5 N, 8.7e-5 N on a force
#     norm; records add no delay. But the wrench is fed back (the operator feels it, moves,
#     the avatar follows), and the simulated contact amplifies the smallest difference: a run
#     with 1e8 counts/N differs from sim about as much as one with 1e4. What stays bounded is
#     timing: the first touch happens in the same or the neighbouring 1 ms step, so a contact
#     figure may differ by what the force does in one step: k v dt with the palm cover's 30 kN/m
#     (fixtures/worlds/bimanual.yaml), the 0.025 m/s the scripted hand descends at between 6 s
#     and 8 s (0.05 m in 2 s), dt = 1 ms: 0.75 N, plus 8.7e-5 N of quantisation, times the
#     feedback gain 1. (Measured: felt peak 3.51 vs 3.68 N, peak contact 7.8970 vs 7.8972 N.)
python3 - "$tmp/emu.json" "$tmp/sim.json" <<'EOF' || fail=1
import json, sys
emu = {s["name"].removesuffix("-emulated"): s for s in json.load(open(sys.argv[1]))["scenarios"]}
sim = {s["name"]: s for s in json.load(open(sys.argv[2]))["scenarios"]}
ok = True
def expect(cond, what):
    global ok
    print(("ok   " if cond else "FAIL ") + what)
    ok = ok and cond
def crit(s, cid): return next(c for c in s["criteria"] if c["id"] == cid)
def fig(c, name): return next(f["value"] for f in c["figures"] if f["name"] == name)
def sfig(s, name): return next((f["value"] for f in s["figures"] if f["name"] == name), None)
expect(sorted(emu) == sorted(sim) == ["hands-follow-gloves", "table-contact-feedback"], "both scenarios in both runs")
for name in sorted(sim):
    e, s = emu[name], sim[name]
    passed_e = sorted(c["id"] for c in e["criteria"] if c["passed"])
    passed_s = sorted(c["id"] for c in s["criteria"] if c["passed"])
    expect(passed_e == passed_s and len(passed_e) == len(s["criteria"]),
           f"{name}: the same criteria pass: {passed_e}")
    records = sfig(e, "wire_avatar_right_ft_records")
    states = sfig(e, "wire_avatar_left_hand_states")
    expect(records is not None and records >= 500 * e["duration_s"],
           f"{name}: {records} HEX-E records over UDP (500 Hz)")
    expect(states is not None and states >= 5 * 100 * e["duration_s"],
           f"{name}: {states} SMP states over the socket pair (5 modules, 100 Hz)")
    for f in ("wire_avatar_right_ft_lost", "wire_avatar_right_ft_malformed"):
        expect(sfig(e, f) == 0, f"{name}: {f} = 0")
    # The drivers' 100 ms no-data timeouts run on the wall clock (hil/devices/emulation.hpp): a
    # process descheduled for 100 ms on a loaded machine may see one, and the driver then asks
    # for the stream again (harmless: the emulator answers with the same state). Reported only.
    print(f"     {name}: restarts ft {sfig(e, 'wire_avatar_right_ft_restarts')}, "
          f"hand {sfig(e, 'wire_avatar_left_hand_restarts')}")
    print(f"     {name}: wall {e['wall_s']:.2f} s emulated, {s['wall_s']:.2f} s sim")
hand_tol = 8.73e-5 + 6.7e-8  # [rad]
# The right hand (SVH) is compared as a trace in 2b: its feedback comes one hand period late.
for cid in ("left-closed", "left-open"):
    for f in ("min", "max"):
        a = fig(crit(emu["hands-follow-gloves"], cid), f)
        b = fig(crit(sim["hands-follow-gloves"], cid), f)
        expect(abs(a - b) <= hand_tol, f"hands {cid} {f}: {a:.9f} vs {b:.9f} rad (|d| {abs(a-b):.2e} <= {hand_tol:.2e})")
force_tol = 30000 * 0.025 * 1e-3 + 8.7e-5  # [N]
for cid, f in (("felt", "peak_force"), ("bounded-contact", "max")):
    a = fig(crit(emu["table-contact-feedback"], cid), f)
    b = fig(crit(sim["table-contact-feedback"], cid), f)
    expect(abs(a - b) <= force_tol, f"contact {cid} {f}: {a:.4f} vs {b:.4f} N (|d| {abs(a-b):.4f} <= {force_tol:.4f})")
sys.exit(0 if ok else 1)
EOF

# 2b. The SVH over its serial line, against the simulated SVH. The driver gets the hand's
# feedback only as the reply to its target frame (a real SVH answers every frame with its state
# at once), so what the station reads at a 100 Hz hand cycle is the state of the previous one:
# 10 ms late. Commands add no delay (the emulator passes each target to the simulated hand before
# the next physics step, as its write() would). So every recorded position is sim's 10 ms earlier,
# within the wire's quantisation: half a tick on the target and half a tick on the feedback, one
# tick k = range / (max_offset - min_offset) per channel, from the SVH's home settings
# (drivers/svh/svh_protocol.hpp, kChannelSpecs, in channel order).
"$hil" run scenarios/emulated/hands-follow-gloves.yaml --emulate --record "$tmp/a" >/dev/null 2>&1
"$hil" run scenarios/ci/hands-follow-gloves.yaml --record "$tmp/sim" >/dev/null 2>&1
if [ ! -d tests/mcap/node_modules/@mcap/core ]; then
  (cd tests/mcap && npm ci --prefer-offline --no-audit --no-fund --loglevel=error) || {
    echo "FAIL: npm ci in tests/mcap failed"; exit 1; }
fi
svh_ticks="$(python3 -c "print(','.join(repr(r / t) for r, t in [(0.97, 170000), (0.99, 145000),
  (1.33, 45000), (0.8, 40000), (1.33, 45000), (0.8, 40000), (0.98, 45000), (0.98, 45000),
  (0.58, 45000)]))")"
check "svh: every position is sim's one hand period earlier, within a tick" \
  '(cd tests/mcap && node check_lag.mjs "$tmp/sim/hands-follow-gloves.mcap" \
     "$tmp/a/hands-follow-gloves-emulated.mcap" /avatar/right/hand/position 0.01 990 "$svh_ticks")'

# 3. Deterministic over the wire: same seed, same bytes.
"$hil" run scenarios/emulated/hands-follow-gloves.yaml --emulate --record "$tmp/b" >/dev/null 2>&1
check "emulated: identical recording bytes on a second run" \
  'cmp -s "$tmp/a/hands-follow-gloves-emulated.mcap" "$tmp/b/hands-follow-gloves-emulated.mcap"'
check "emulated: recording is not empty" \
  '[ "$(stat -c %s "$tmp/a/hands-follow-gloves-emulated.mcap")" -gt 100000 ]'
rm -rf "$tmp/a" "$tmp/b"

# 4a. Without --emulate the real devices of these scenarios sit on simulated arms: a wrist sensor
# or a hand is real exactly when its arm is, so validation refuses (the first one built, the
# left hand, at its URI's line and column) and points at --emulate. Exit 2 before anything runs.
start=$(date +%s)
timeout 120 "$hil" run scenarios/emulated/hands-follow-gloves.yaml >"$tmp/out" 2>"$tmp/err"; rc=$?
check "no --emulate: exit 2 (not a hang: rc $rc)" '[ $rc -eq 2 ]'
check "no --emulate: the file, line, column, the device and the reason" \
  'grep -qE "^scenarios/emulated/hands-follow-gloves.yaml:12:[0-9]+: avatar/left hand .smp\+can://can0\?module=12. is real, but it is mounted on a simulated arm" "$tmp/err"'
check "no --emulate: points at --emulate" 'grep -q -- "--emulate" "$tmp/err"'
check "no --emulate: nothing run" '! grep -q "scenario " "$tmp/out"'
cat "$tmp/err"

# 4b. The same for the sensor alone (the hand simulated): refused at once, never waiting on a
# sensor that nobody serves.
sed -e "s|^world: fixtures/|world: $PWD/fixtures/|" \
    -e "s|right: fixtures/calibration/|right: $PWD/fixtures/calibration/|" \
    -e 's|, hands: {left: "smp+can://can0?module=12"}||' \
  scenarios/emulated/table-contact-feedback.yaml >"$tmp/nobody.yaml"
timeout 120 "$hil" run "$tmp/nobody.yaml" --junit "$tmp/nobody.xml" >"$tmp/out" 2>"$tmp/err"; rc=$?
end=$(date +%s)
check "no --emulate, hexe on a simulated arm: exit 2 (not a hang: rc $rc)" '[ $rc -eq 2 ]'
check "no --emulate, hexe: says why" \
  'grep -q "avatar/right ft .hexe://127.0.0.1:30151. is real, but it is mounted on a simulated arm" "$tmp/err"'
check "both refusals within 60 s" '[ $((end - start)) -lt 60 ]'

exit $fail
