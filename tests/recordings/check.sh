#!/usr/bin/env bash
# Recordings before and after a change that must not change behaviour (issue #14, the house
# redesign): records scenarios/ci and scenarios/safety at their default seeds with BUILD's hil
# and compares each file's SHA-256 against a list taken before the change. Prints one line per
# recording and exits 1 if any differs or is missing. (scenarios/emulated is not compared: its
# recordings differ between two runs of the same binary, since the emulators' set-up clock runs
# on the wall clock; hil/devices/emulation.hpp.)
#
#   tests/recordings/check.sh [BUILD] [HASHES]           compare (default build/, pre-14.sha256)
#   tests/recordings/check.sh --write [BUILD] [HASHES]   take the list (run on the old tree)
#
# Not part of CTest: later issues change behaviour on purpose (and write a new list then).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
write=0
if [ "${1:-}" = "--write" ]; then write=1; shift; fi
build="${1:-$root/build}"
hashes="${2:-$here/pre-14.sha256}"
hil="$build/hil/hil"
[ -x "$hil" ] || hil="$build/hil/cli/hil"
[ -x "$hil" ] || { echo "check.sh: no hil binary in $build" >&2; exit 2; }

out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cd "$root"
# Exit 1 (a criterion failed) still leaves a recording to compare; only bad input (2) stops here.
for set in ci safety; do
  # The signals only (--scene-rate 0): the scene and its attachments came after the lists.
  rc=0; "$hil" run "scenarios/$set" --jobs 2 --record "$out/$set" --scene-rate 0 >/dev/null || rc=$?
  [ "$rc" -le 1 ] || { echo "check.sh: hil run scenarios/$set exited $rc" >&2; exit 2; }
done

(cd "$out" && find . -name '*.mcap' | sed 's|^\./||' | sort | xargs sha256sum) >"$out/now.sha256"
if [ "$write" = 1 ]; then
  cp "$out/now.sha256" "$hashes"
  echo "wrote $(wc -l <"$hashes") hashes to $hashes"
  exit 0
fi
status=0
while read -r sum file; do
  now=$(awk -v f="$file" '$2 == f { print $1 }' "$out/now.sha256")
  if [ -z "$now" ]; then echo "missing    $file"; status=1
  elif [ "$now" = "$sum" ]; then echo "identical  $file"
  else echo "DIFFERS    $file"; status=1; fi
done <"$hashes"
while read -r _ file; do
  grep -q " $file\$" "$hashes" || { echo "new        $file"; status=1; }
done <"$out/now.sha256"
echo "$(grep -c . "$hashes") recordings compared: $([ $status = 0 ] && echo all identical || echo DIFFERENCES)"
exit $status
