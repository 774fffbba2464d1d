#!/usr/bin/env bash
# scenarios/udp: the safety scenarios link-outage-hold and push-reflex-recovery with
# `link: {transport: udp}`: hil run starts the avatar station as a child process on loopback,
# both stations run in real time, and the results come back as one scenario each:
#   - both pass (exit 0), every criterion of the file judged (the `arm: all` ones by both
#     stations: `<id> (operator)` and `<id> (avatar)`), in JUnit and JSON;
#   - each station wrote its recording (<scenario>.mcap, <scenario>-avatar.mcap);
#   - the link carried thousands of datagrams each way and refused none (no hostile sender
#     here), and the two clock offset estimates are within half a round trip of 0 (one machine,
#     one CLOCK_MONOTONIC, both t = 0 at one instant), plus 20 us: a poll stamps every datagram
#     it reads with the time it began;
#   - the temporary key folder is gone afterwards.
# About 45 s of wall time (15 s and 20 s of scenario, each with 2.5 s of start-up lead).
source "$(dirname "$0")/lib/harness.bash" "$@"
mkdir "$tmp/t"
TMPDIR="$tmp/t" "$hil" run scenarios/udp --junit "$tmp/udp.xml" --json "$tmp/udp.json" \
  --record "$tmp/rec" >"$tmp/out" 2>"$tmp/err"; rc=$?
check "scenarios/udp pass (exit $rc)" '[ $rc -eq 0 ]'
check "the key folder is removed" '[ -z "$(ls -A "$tmp/t")" ]'
for s in udp-link-outage-hold udp-push-reflex-recovery; do
  check "$s: the operator's recording" '[ -s "$tmp/rec/$s.mcap" ]'
  check "$s: the avatar's recording" '[ -s "$tmp/rec/$s-avatar.mcap" ]'
done
python3 - "$tmp/udp.json" <<'PY' || fail=1
import json, sys
doc = json.load(open(sys.argv[1]))
bad = 0
def need(what, ok):
    global bad
    if not ok:
        print("FAIL:", what)
        bad = 1
by = {s["name"]: s for s in doc["scenarios"]}
ids = {n: [c["id"] for c in s["criteria"]] for n, s in by.items()}
need("link-outage-hold's criteria: " + str(ids.get("udp-link-outage-hold")),
     ids.get("udp-link-outage-hold") == ["right-holds", "left-holds", "outage-seen", "tracking-4",
                                         "no_reflex-5 (operator)", "no_reflex-5 (avatar)",
                                         "within_limits-6 (operator)", "within_limits-6 (avatar)"])
need("push-reflex-recovery's criteria: " + str(ids.get("udp-push-reflex-recovery")),
     ids.get("udp-push-reflex-recovery") == ["stops", "back", "tracks-again", "left-unaffected",
                                             "within_limits-5 (operator)",
                                             "within_limits-5 (avatar)"])
for n, s in by.items():
    f = {x["name"]: x["value"] for x in s["figures"]}
    need(n + ": datagrams down", f.get("udp_down_received", 0) > 5000)
    need(n + ": datagrams up", f.get("avatar_udp_up_received", 0) > 5000)
    for cause in ["bad_tag", "replay", "truncated", "oversized", "malformed", "wrong_version"]:
        need(n + ": none refused as " + cause,
             f.get("udp_down_" + cause) == 0 and f.get("avatar_udp_up_" + cause) == 0)
    for side in ["left", "right"]:
        for who in ["", "avatar_"]:
            off = f.get(who + "udp_" + side + "_clock_offset")
            rtt = f.get(who + "udp_" + side + "_rtt_min")
            need(n + ": " + who + side + " clock offset %s within half of %s" % (off, rtt),
                 off is not None and rtt is not None and abs(off) <= rtt / 2 + 20e-6)
    need(n + ": both started at t = 0 together",
         f.get("station_start_late") == 0 and f.get("avatar_station_start_late") == 0)
sys.exit(bad)
PY
check "JUnit names the avatar's criteria" 'grep -q "within_limits-6 (avatar)" "$tmp/udp.xml"'
[ $fail -ne 0 ] && cat "$tmp/out" "$tmp/err"
exit $fail
