#!/usr/bin/env bash
# `hil reach` (the paper's Table I): both mountings' reached / missed / percent over the
# documented pose set beside the paper's, and single poses with known answers.
# Run from the repository root: bash tests/cli/reach.sh path/to/hil
source "$(dirname "$0")/lib/harness.bash" "$@"

"$hil" reach >"$tmp/out" 2>"$tmp/err"; rc=$?
check "hil reach: exit 0" '[ $rc -eq 0 ]'
cat "$tmp/out"
row() { grep "^$1 " "$tmp/out"; }
check "both mountings, reached + missed = 2959 each" \
  '[ "$(row initial | awk "{print \$2 + \$3}")" -eq 2959 ] && [ "$(row optimized | awk "{print \$2 + \$3}")" -eq 2959 ]'
check "the paper's numbers beside ours" \
  'row initial | grep -q "1795 *1164 *60.6 %" && row optimized | grep -q "2848 *111 *96.3 %"'
check "the percentages are reached / 2959" \
  'row initial | awk "{exit !(sprintf(\"%.1f\", 100 * \$2 / 2959) == \$4)}"'
check "the optimized mounting reaches more (the paper's finding)" \
  '[ "$(row optimized | awk "{print \$2}")" -gt "$(row initial | awk "{print \$2}")" ]'
"$hil" reach --seed 2 >"$tmp/out2"; "$hil" reach >"$tmp/out1"
check "same seed, same table; another seed, another set" \
  'cmp -s "$tmp/out" "$tmp/out1" && ! cmp -s "$tmp/out" "$tmp/out2"'

# The left operator palm's start pose in fixtures/worlds/bimanual.yaml (palm down, fingers
# forward, at (0.30, 0.20, 0.85) m): the initial mounting's arm stands there at t = 0.
"$hil" reach --pose 0.30 0.20 0.85 1 0 0 0 >"$tmp/out"
check "the world's start pose: reached with the initial mounting" 'grep -q "^initial: reached" "$tmp/out"'
"$hil" reach --pose 0.30 0.20 2.85 1 0 0 0 >"$tmp/out"
check "2 m above it: missed by both" \
  'grep -q "^initial: missed" "$tmp/out" && grep -q "^optimized: missed" "$tmp/out"'
"$hil" reach --pose 0.30 0.20 0.85 1 1 0 0 >"$tmp/out" 2>"$tmp/err"; rc=$?
check "a quaternion not of unit length: exit 2, said" '[ $rc -eq 2 ] && grep -q "unit length" "$tmp/err"'
"$hil" reach --initial "$tmp/nothing.urdf" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "a URDF that is not there: exit 2, named" '[ $rc -eq 2 ] && grep -q "nothing.urdf" "$tmp/err"'
exit $fail
