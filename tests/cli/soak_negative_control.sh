#!/usr/bin/env bash
# The negative control of the stale-command hold (issue 19): scenarios/soak/link-cut-hold-off is
# link-cut-drift with the hold broken on purpose (stale_timeout and max_command_age of 100 s).
# It must be the same run judged by the same criteria, and on every seed of 1-10 exactly the
# hold and drift criteria must fail, each drifting past its bound, while the positive
# scenario passes them.
#   bash tests/cli/soak_negative_control.sh path/to/hil   (from the repository root)
source "$(dirname "$0")/lib/harness.bash" "$@"
positive=scenarios/soak/link-cut-drift.yaml
control=scenarios/soak/link-cut-hold-off.yaml
# Same everything from `duration:` on but the controllers line and the control's expect.
strip() { sed -n '/^duration:/,$p' "$1" | grep -v '^  avatar: \|^  # \|^expect: \|^               '; }
check "the control is the positive run with only the avatar's stale settings changed" \
  'diff <(strip $positive) <(strip $control) >"$tmp/diff"'
[ -s "$tmp/diff" ] && cat "$tmp/diff"
check "the control sets both stale settings out of reach" \
  'grep -qx "  avatar: {init_duration: 0.5, stale_timeout: 100.0, max_command_age: 100.0}" $control'
"$hil" run "$positive" "$control" --seeds 1-10 --jobs 2 --json "$tmp/runs.json" \
  >"$tmp/out" 2>"$tmp/err"; rc=$?
check "both pass as scenarios on seeds 1-10 (exit 0, got $rc)" '[ $rc -eq 0 ]'
[ $rc -eq 0 ] || cat "$tmp/out" "$tmp/err"
python3 - "$tmp/runs.json" >"$tmp/report" <<'PY'
import json, sys
# The bounds of link-cut-drift: what the operator moves in 0.1 s at 1, 3 and 10 cm/s.
bounds = {"drift-1cm": 0.001, "drift-3cm": 0.003, "drift-10cm": 0.010}
holds = {"right-holds-fast", "left-holds-fast", "right-holds-slow"}
listed = set(bounds) | holds
for s in json.load(open(sys.argv[1]))["scenarios"]:
    failed = {c["id"] for c in s["criteria"] if not c["passed"]}
    drift = {c["id"]: next(f["value"] for f in c["figures"] if f["name"] == "max_drift")
             for c in s["criteria"] if c["id"] in bounds}
    if s["name"] == "link-cut-hold-off":
        ok = failed == listed and all(drift[k] > bounds[k] for k in bounds)
    else:
        ok = not failed and all(drift[k] < 0.9 * bounds[k] for k in bounds)
    print(s["name"], s["seed"], "ok" if ok else "BAD", sorted(failed),
          {k: round(v, 4) for k, v in sorted(drift.items())})
PY
check "20 runs judged" '[ "$(wc -l <"$tmp/report")" -eq 20 ]'
check "every seed: the control fails exactly the hold and drift criteria (drift past its bound), the positive none (drift < 0.9 x bound)" \
  '! grep -q " BAD " "$tmp/report"'
grep " BAD " "$tmp/report"
exit $fail
