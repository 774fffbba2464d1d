#!/usr/bin/env bash
# `hil calibrate-ft` on the simulated arm writes a calibration file that reads back: the
# fixture mounts a 1.0 kg hand after the sensor (fixtures/urdf/panda_ft_hand.urdf) and we set
# a 3 N z bias.
set -u
hil="$1"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
fail=0
"$hil" calibrate-ft --bias 0 0 3 0 0 0 --seed 5 --out "$out/cal.yaml" > "$out/log" 2>&1
rc=$?
[ $rc -eq 0 ] || { echo "FAIL: calibrate-ft exited $rc"; cat "$out/log"; exit 1; }
mass=$(sed -n 's/^mass: \([0-9.e+-]*\).*/\1/p' "$out/cal.yaml")
fz=$(sed -n 's/^force_bias: \[[^,]*, [^,]*, \([^]]*\)\].*/\1/p' "$out/cal.yaml")
awk -v m="$mass" 'BEGIN { exit !(m > 0.98 && m < 1.02) }' || { echo "FAIL: mass $mass not 1.0 +- 2 %"; fail=1; }
awk -v f="$fz" 'BEGIN { exit !(f > 2.95 && f < 3.05) }' || { echo "FAIL: z bias $fz not 3 N"; fail=1; }
"$hil" calibrate-ft --out "$out/no/such/dir/cal.yaml" > /dev/null 2> "$out/err"
rc=$?
[ $rc -eq 2 ] || { echo "FAIL: unwritable output exited $rc, want 2"; fail=1; }
grep -q "cal.yaml" "$out/err" || { echo "FAIL: unwritable output not named"; fail=1; }
# Real devices: the FCI driver is not built here; the command says so and touches nothing.
"$hil" calibrate-ft --arm fci://robot.invalid --ft hexe://127.0.0.1 --out "$out/real.yaml" > /dev/null 2> "$out/err"
rc=$?
[ $rc -eq 2 ] || { echo "FAIL: fci:// without libfranka exited $rc, want 2"; fail=1; }
grep -q "libfranka" "$out/err" || { echo "FAIL: the missing FCI driver is not explained"; fail=1; }
[ ! -e "$out/real.yaml" ] || { echo "FAIL: a file was written without a calibration"; fail=1; }
exit $fail
