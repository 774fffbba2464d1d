#!/usr/bin/env bash
# Every C++ file of controllers/, drivers/, hil/ and tests/ is as .clang-format lays it out
# (Debian 12's clang-format 14; scripts/deps.sh installs it). Prints the files that are not and
# the command that fixes them.
set -u
cd "$(dirname "$0")/../.."
command -v clang-format >/dev/null || { echo "FAIL: clang-format is not installed (scripts/deps.sh)"; exit 1; }
files=()
while IFS= read -r f; do files+=("$f"); done < <(
  git ls-files 'controllers/*.[ch]pp' 'drivers/*.[ch]pp' 'hil/*.[ch]pp' 'tests/*.[ch]pp' 'tests/*.h' 2>/dev/null ||
    find controllers drivers hil tests -name '*.[ch]pp' -o -name '*.h')
bad=()
# One clang-format over every file (a process per file took 43 s of CI); only when that finds
# something, the files one by one, to name them.
if ! clang-format --dry-run -Werror "${files[@]}" >/dev/null 2>&1; then
  for f in "${files[@]}"; do
    clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
  done
fi
if ((${#bad[@]})); then
  echo "FAIL: ${#bad[@]} file(s) not formatted; fix with: clang-format -i ${bad[*]}"
  exit 1
fi
echo "ok: every C++ file is formatted"
