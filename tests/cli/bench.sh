#!/usr/bin/env bash
# `hil bench --emulator` drives the real drivers against their in-process emulators and reports
# figures that must match what the emulators were configured with:
#   hexe://   the emulator streams a constant wrench plus Gaussian noise (given below) at 500 Hz:
#             per-axis mean = that wrench, std = that noise, rate = 500 Hz;
#   svh://    the SVH emulator's free-motion current is capped at 30 % of each channel's limit
#             (drivers/svh/README.md): every channel's peak current = 0.3 x limit_A;
#   smp+can:// likewise for the SMP modules (30 % of 0.4 A = 0.12 A).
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
# No --emulator: the real CAN socket. This kernel has none; elsewhere can0 may be missing.
expect2 "CAN" "smp+can://hilnocan0?module=12"
exit $fail
