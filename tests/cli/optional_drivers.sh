#!/usr/bin/env bash
# Devices whose drivers need a vendor SDK that Debian does not package (fci:// needs libfranka
# 0.9, senseglove:// needs SGCore): `hil run` refuses them before running anything (exit 2)
# and says why; a malformed URI of theirs is refused for what is wrong with it. On a build
# without the SDKs (as here) the message says hil was built without them.
#   bash tests/cli/optional_drivers.sh path/to/hil
source "$(dirname "$0")/lib/harness.bash" "$@"

scenario() {  # name stations-yaml
  sed -e "s|^world: fixtures/|world: $PWD/fixtures/|" \
      -e "s|^operator:|stations:\n$2\noperator:|" scenarios/ci/hands-follow-gloves.yaml > "$tmp/$1.yaml"
}
run() {  # name
  "$hil" run "$tmp/$1.yaml" > "$tmp/$1.out" 2> "$tmp/$1.err"
  echo $?
}

# A real arm carries its real sensor (with its calibration) and no simulated hand.
mounted='ft: {right: "hexe://192.168.1.1"}, hands: {right: "svh:///dev/ttyUSB0"}}'
calibration="calibration: {avatar: {right: $PWD/fixtures/calibration/avatar-right.yaml}}"
scenario fci "  avatar: {arms: {right: \"fci://172.16.0.2\", left: sim}, $mounted\n$calibration"
rc=$(run fci)
check "fci:// without libfranka: exit 2" '[ "$rc" -eq 2 ]'
check "fci:// without libfranka: says hil was built without libfranka" \
  'grep -q "hil was built without libfranka" "$tmp/fci.err"'
check "fci:// without libfranka: names the URI" 'grep -q "fci://172.16.0.2" "$tmp/fci.err"'
check "fci:// without libfranka: nothing ran" '! grep -q "passed\|failed" "$tmp/fci.out"'

scenario fciport "  avatar: {arms: {right: \"fci://172.16.0.2:1337\", left: sim}, $mounted\n$calibration"
rc=$(run fciport)
check "fci:// with a port: exit 2" '[ "$rc" -eq 2 ]'
check "fci:// with a port: says FCI's ports are fixed" 'grep -q "fixed ports" "$tmp/fciport.err"'

scenario glove '  operator: {gloves: {right: "senseglove://right", left: sim}}'
rc=$(run glove)
check "senseglove:// without SGCore: exit 2" '[ "$rc" -eq 2 ]'
check "senseglove:// without SGCore: says hil was built without SGCore" \
  'grep -q "hil was built without SGCore" "$tmp/glove.err"'

scenario badglove '  operator: {gloves: {right: "senseglove://middle", left: sim}}'
rc=$(run badglove)
check "senseglove://middle: exit 2" '[ "$rc" -eq 2 ]'
check "senseglove://middle: says right or left" 'grep -q "right or left" "$tmp/badglove.err"'

"$hil" bench fci://172.16.0.2 > /dev/null 2> "$tmp/bench.err"; rc=$?
check "hil bench fci:// without libfranka: exit 2" '[ $rc -eq 2 ]'
check "hil bench fci:// without libfranka: says so" 'grep -q "hil was built without libfranka" "$tmp/bench.err"'

# hil bench senseglove://: the glove routine exists (tests/senseglove_bench_test.cpp runs it over
# the SGCore stand-in); without SGCore it says what to build and touches nothing.
"$hil" bench senseglove://right > "$tmp/gb.out" 2> "$tmp/gb.err"; rc=$?
check "hil bench senseglove:// without SGCore: exit 2" '[ $rc -eq 2 ]'
check "hil bench senseglove:// without SGCore: says what to build" \
  'grep -q "senseglove://right: hil was built without SGCore.*-DSGCORE_ROOT=.*nothing was touched" "$tmp/gb.err"'
check "hil bench senseglove:// without SGCore: prints no report" '[ ! -s "$tmp/gb.out" ]'
"$hil" bench senseglove://middle > /dev/null 2> "$tmp/gb.err"; rc=$?
check "hil bench senseglove://middle: exit 2, says right or left" \
  '[ $rc -eq 2 ] && grep -q "right or left" "$tmp/gb.err"'
"$hil" bench --emulator senseglove://left > /dev/null 2> "$tmp/gb.err"; rc=$?
check "hil bench --emulator senseglove://: exit 2, no emulator" \
  '[ $rc -eq 2 ] && grep -q "no emulator for the SenseGlove" "$tmp/gb.err"'
exit $fail
