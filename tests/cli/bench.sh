#!/usr/bin/env bash
# `hil bench --emulator` drives the real drivers against their in-process emulators and reports
# figures that must match what the emulators were configured with:
#   hexe://   the emulator streams a constant wrench plus Gaussian noise (given below) at 500 Hz:
#             per-axis mean = that wrench, std = that noise, rate = 500 Hz;
#   svh://    the SVH emulator's free-motion current is capped at 30 % of each channel's limit
#             (drivers/svh/README.md): every channel's peak current = 0.3 x limit_A;
#   smp+can:// likewise for the SMP modules (30 % of 0.4 A = 0.12 A).
#   fci://    no FCI emulation here (no libfranka): the arm routine runs on the simulated Panda
#             (SimArm) in its ready pose {0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4}; its figures are
#             the 1 ms physics step, that pose's margins to the Panda's documented limits, and
#             a swing of joint 7 by +-0.05 rad at 15/8 x 0.05 / 1 s = 0.09375 rad/s peak.
# And bad input exits 2 with a message.
set -u
hil="$1"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
fail=0
note() { echo "FAIL: $*"; fail=1; }

# ---- F/T: 2 s of a HEX-E at 500 Hz, wrench (2, -1, 5 N; 0.3, 0.1, -0.2 Nm), noise 0.1 N / 0.005 Nm.
"$hil" bench --emulator --duration 2 --emulator-wrench 2 -1 5 0.3 0.1 -0.2 \
  --emulator-noise 0.1 0.005 --emulator-seed 3 hexe://192.0.2.1 > "$out/ft" 2> "$out/ft.err"
rc=$?
[ $rc -eq 0 ] || { note "bench hexe exited $rc"; cat "$out/ft" "$out/ft.err"; }
rate=$(awk '$1 == "rate_hz" { print $2 }' "$out/ft")
awk -v r="$rate" 'BEGIN { exit !(r > 475 && r < 525) }' || note "rate $rate Hz not 500 +- 5 %"
# About 900 samples: the mean is within 6 standard errors (0.1/30 N, 0.005/30 Nm), the sample
# standard deviation within 15 % (its relative standard error is 1/sqrt(2n) = 2.4 %).
check_axis() {  # name want_mean want_std mean_tol
  line=$(awk -v a="$1" '$1 == "axis" && $2 == a' "$out/ft")
  [ -n "$line" ] || { note "no line for axis $1"; return; }
  echo "$line" | awk -v m="$2" -v s="$3" -v t="$4" '{
    ok = ($4 - m < t && m - $4 < t) && ($6 > 0.85 * s && $6 < 1.15 * s); exit !ok }' ||
    note "axis $1: '$line' not mean $2 +- $4, std $3 +- 15 %"
}
check_axis Fx 2 0.1 0.02
check_axis Fy -1 0.1 0.02
check_axis Fz 5 0.1 0.02
check_axis Tx 0.3 0.005 0.001
check_axis Ty 0.1 0.005 0.001
check_axis Tz -0.2 0.005 0.001
grep -q "^result ok" "$out/ft" || note "hexe bench result not ok"

# ---- SVH: 9 channels, each moved 50 % / 99 % / 0 %, peak current 0.3 x limit.
check_hand() {  # file channels
  n=$(grep -c '^channel [0-9]' "$1")
  [ "$n" -eq "$2" ] || note "$1: $n channel lines, want $2"
  awk '/^channel [0-9]/ {
    limit = $7; reached = $9; err = $13; peak = $15
    if (reached != "3/3") { print "not all moves reached: " $0; bad = 1 }
    if (err > 0.001) { print "final error above 1e-3 rad: " $0; bad = 1 }
    if (peak < 0.3 * limit - 0.0015 || peak > 0.3 * limit + 0.0015) { print "peak current not 0.3 x limit: " $0; bad = 1 }
  } END { exit bad }' "$1" || note "$1: channel figures"
  grep -q "^result ok" "$1" || note "$1: result not ok"
}
"$hil" bench --emulator svh:///dev/ttyUSB0 > "$out/svh" 2> "$out/svh.err"
rc=$?
[ $rc -eq 0 ] || { note "bench svh exited $rc"; cat "$out/svh" "$out/svh.err"; }
check_hand "$out/svh" 9

# ---- SMP/CAN (SIH, modules 12..16) over a socket pair.
"$hil" bench --emulator "smp+can://can0?module=12" > "$out/smp" 2> "$out/smp.err"
rc=$?
[ $rc -eq 0 ] || { note "bench smp+can exited $rc"; cat "$out/smp" "$out/smp.err"; }
check_hand "$out/smp" 5
grep -q "modules 12..16" "$out/smp" || note "smp bench does not name modules 12..16"

# ---- Arm: 2 s read-only on the simulated Panda standing in for fci://192.0.2.10.
"$hil" bench --emulator --duration 2 fci://192.0.2.10 > "$out/arm" 2> "$out/arm.err"
rc=$?
[ $rc -eq 0 ] || { note "bench fci (read-only) exited $rc"; cat "$out/arm" "$out/arm.err"; }
grep -q "protocol is not emulated" "$out/arm" || note "the arm emulator does not say it is not FCI's protocol"
# The simulated arm steps exactly 1 ms, and the run is paced to the wall clock: both rates
# 1000 Hz +- 5 %; 2 s of stamps 0 .. 2000 ms are 2001 states, none missing.
awk '$1 == "stamp_rate_hz" { r = $2 } END { exit !(r > 950 && r < 1050) }' "$out/arm" || note "stamp rate not 1000 Hz +- 5 %"
awk '$1 == "arrival_rate_hz" { r = $2 } END { exit !(r > 950 && r < 1050) }' "$out/arm" || note "arrival rate not 1000 Hz +- 5 %"
grep -q "^states 2001$" "$out/arm" || note "not 2001 states in 2 s"
grep -q "^stamp_interval_ms .* missing 0 " "$out/arm" || note "stamps missing"
# Margins of the ready pose to the nearer limit (libfranka.md 5), by hand:
#   J1, J3, J5: 0 in +-2.8973 -> 2.8973 (50 %)
#   J2: -0.785398 - (-1.7628) = 0.977402 (27.72 % of 3.5256)
#   J4: -2.356194 - (-3.0718) = 0.715606 (23.84 % of 3.002)
#   J6: 1.570796 - (-0.0175) = 1.588296 (42.13 % of 3.77)
#   J7: 2.8973 - 0.785398 = 2.111902 (36.45 % of 5.7946)
check_margin() {  # joint margin_rad pct
  line=$(awk -v j="$1" '$1 == "joint" && $2 == j' "$out/$4")
  echo "$line" | awk -v m="$2" -v p="$3" '{
    for (i = 1; i < NF; i++) { if ($i == "margin_min_rad") mm = $(i + 1); if ($i == "margin_pct") pp = $(i + 1) }
    exit !(mm - m < 1e-4 && m - mm < 1e-4 && pp - p < 0.01 && p - pp < 0.01 && $NF == "ok") }' ||
    note "$4: joint $1: '$line' not margin $2 rad ($3 %), status ok"
}
check_margin 1 2.8973 50.00 arm
check_margin 2 0.977402 27.72 arm
check_margin 3 2.8973 50.00 arm
check_margin 4 0.715606 23.84 arm
check_margin 5 2.8973 50.00 arm
check_margin 6 1.588296 42.13 arm
check_margin 7 2.111902 36.45 arm
# tau_ext at rest: the simulated arm has no torque-sensor noise, its device model is built from
# the same URDF as the simulated links, and the brakes hold it still, so the residual is
# numerical only: below 1e-3 Nm on every joint (the contact threshold is 12-20 Nm).
awk '$1 == "tau_ext" { n++; if ($9 > 1e-3 || $8 != "max_abs") { print "tau_ext at rest: " $0; bad = 1 } } END { exit bad || n != 7 }' "$out/arm" ||
  note "tau_ext at rest not below 1e-3 Nm on all 7 joints"
grep -q "(not sent: read-only)" "$out/arm" || note "read-only bench claims to have sent thresholds"
grep -q "^collision_thresholds_check ok" "$out/arm" || note "default thresholds not ok"
grep -q "^mode_start idle" "$out/arm" || note "mode at start not idle"
grep -q "^move_" "$out/arm" && note "read-only bench moved"
grep -q "^result ok" "$out/arm" || note "arm read-only result not ok"

# ---- Arm: --move. Joint 7 swings +A, -A, back (A = 0.05 rad) in 1 + 2 + 1 s, held 0.5 s.
"$hil" bench --emulator --duration 1 --move fci://192.0.2.10 > "$out/move" 2> "$out/move.err"
rc=$?
[ $rc -eq 0 ] || { note "bench fci --move exited $rc"; cat "$out/move" "$out/move.err"; }
grep -q "^move_end completed" "$out/move" || note "move not completed"
# Reached +-0.05 rad within 1 mrad. Tracking: joint 7's lag is I a / K plus one cycle's travel;
# with I (link 7 + hand) below 0.05 kg m^2, peak a = 10/sqrt(3) x 0.05 / 1 s^2 = 0.289 rad/s^2,
# K = 50 Nm/rad: < 3e-4 rad, and 0.094 rad/s x 1 ms ~ 1e-4 rad; so < 1 mrad.
awk '$1 == "move_reached_rad" { exit !($3 > -0.051 && $3 < -0.049 && $5 > 0.049 && $5 < 0.051) }' "$out/move" ||
  note "move amplitude not +-0.05 rad: $(grep '^move_reached_rad' "$out/move")"
awk '$1 == "move_tracking_error_rad" { exit !($3 < 0.001) }' "$out/move" ||
  note "tracking error not below 1 mrad: $(grep '^move_tracking_error_rad' "$out/move")"
# Peak speed of joint 7: the plan's 0.09375 rad/s (+- 5 %), never above 0.1; the held joints
# below 0.01 rad/s.
awk '$1 == "move_peak_velocity_rad_s" { ok = $8 > 0.089 && $8 < 0.0985 && $8 <= 0.1
  for (i = 2; i <= 7; i++) ok = ok && $i < 0.01; exit !ok }' "$out/move" ||
  note "move speeds: $(grep '^move_peak_velocity_rad_s' "$out/move")"
# Commanded torque (gravity excluded): the device compensates gravity, so only joint 7's
# inertia is loaded, I a <= 0.05 x 0.289 = 0.015 Nm: every joint below 0.2 Nm, far under the
# documented 87 / 12 Nm and the bench's 10 % cap.
awk '$1 == "move_peak_torque_Nm" { ok = 1; for (i = 2; i <= 8; i++) ok = ok && $i < 0.2; exit !ok }' "$out/move" ||
  note "move torques: $(grep '^move_peak_torque_Nm' "$out/move")"
grep -q "(sent before the move)" "$out/move" || note "thresholds not sent before the move"
check_margin 7 2.061902 35.58 move  # 2.111902 - 0.05 at the top of the swing
grep -q "^result ok" "$out/move" || note "arm move result not ok"

# ---- Arm: a 40 N push on the hand during the move (the Cartesian reflex threshold is 20 N):
# the move stops on the reflex, says so, and the bench fails (exit 1).
"$hil" bench --emulator --duration 0.5 --move --emulator-push 0 40 0 fci://192.0.2.10 > "$out/push" 2> "$out/push.err"
rc=$?
[ $rc -eq 1 ] || { note "bench fci --move with a push exited $rc, want 1"; cat "$out/push" "$out/push.err"; }
grep -q "^move_end reflex mode reflex errors .*cartesian_reflex" "$out/push" ||
  note "push: $(grep '^move_end' "$out/push") (want a cartesian_reflex)"
grep -q "^result FAIL" "$out/push" || note "push: result not FAIL"
grep -q "ended early: reflex" "$out/push.err" || note "push: stderr does not say the move ended on a reflex"

# ---- Bad input: exit 2 and a message that says what is wrong.
expect2() {  # pattern args...
  pattern="$1"; shift
  "$hil" bench "$@" > /dev/null 2> "$out/err"
  rc=$?
  [ $rc -eq 2 ] || note "bench $* exited $rc, want 2"
  grep -q -- "$pattern" "$out/err" || { note "bench $*: message lacks '$pattern'"; cat "$out/err"; }
}
expect2 "unknown device URI" foo://bar
expect2 "module=ID is required" "smp+can://can0"
expect2 "host" --emulator hexe://
expect2 "built without libfranka" fci://robot.invalid
expect2 "fixed ports" fci://robot.invalid:1337
expect2 "fixed ports" --emulator fci://robot.invalid:1337
expect2 "built without libfranka" --move fci://robot.invalid
expect2 "duration must be in" --emulator --duration 0 fci://robot.invalid
expect2 "move is for arms" --emulator --move hexe://192.0.2.1
expect2 "needs --emulator and --move" --emulator --emulator-push 0 40 0 fci://robot.invalid
expect2 "needs its fixture" --emulator --emulator-urdf no/such.urdf fci://robot.invalid
# No --emulator: the real CAN socket. This kernel has none; elsewhere can0 may be missing.
expect2 "CAN" "smp+can://hilnocan0?module=12"
exit $fail
