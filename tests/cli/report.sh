#!/usr/bin/env bash
# `hil run --report DIR` end to end: two scenarios in two child processes (--jobs 2) write their
# pages, the parent the index; the pages carry everything inline (no http(s) resource). Then
# Debian's headless Chromium opens a page: the script in it must have drawn every chart (one
# uPlot <canvas> each, data-status="ok" on <body>; the Fig. 6 chart, predictive-model-right,
# and the Fig. 7 one, palm-normal-force, among them) without a JavaScript error
# (data-js-errors="0", and no "Uncaught" on the console), and takes a screenshot (kept in
# $HIL_REPORT_ARTIFACTS when that is set). Without a Chromium that runs, the browser part is
# skipped with a message saying so.
set -u
hil="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
report="$tmp/report"

"$hil" run scenarios/ci/table-contact-feedback.yaml scenarios/ci/avatar-init-fade.yaml \
  --jobs 2 --no-progress --report "$report" >"$tmp/run.txt" 2>&1
rc=$?
if [ "$rc" -gt 1 ]; then
  echo "FAIL: hil run --report exited $rc"
  cat "$tmp/run.txt"
  exit 1
fi
for f in index.html table-contact-feedback.html avatar-init-fade.html; do
  if [ ! -s "$report/$f" ]; then echo "FAIL: $f was not written"; fail=1; fi
done
for page in table-contact-feedback avatar-init-fade; do
  if ! grep -q "href=\"$page.html\"" "$report/index.html"; then
    echo "FAIL: index.html does not link $page.html"
    fail=1
  fi
done
if grep -qE '(src|href)="(https?:)?//' "$report"/*.html; then
  echo "FAIL: a page loads something from the network"
  fail=1
fi
[ "$fail" -eq 0 ] || exit 1

browser=""
for b in chromium chromium-browser; do
  if command -v "$b" >/dev/null 2>&1; then browser="$b"; break; fi
done
if [ -z "$browser" ]; then
  echo "SKIP: no chromium on the PATH (scripts/deps.sh installs Debian's chromium); the pages were written but not opened in a browser"
  exit 0
fi
# The flags this machine needs (no network, root, no GPU); a fresh profile each time.
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run
       --disable-background-networking --disable-component-update --disable-sync
       --disable-dev-shm-usage --user-data-dir="$tmp/profile" --virtual-time-budget=15000
       --enable-logging=stderr --v=0)
page="file://$report/table-contact-feedback.html"
timeout 120 "$browser" "${flags[@]}" --dump-dom "$page" >"$tmp/dom.html" 2>"$tmp/chromium.err"
rc=$?
if [ "$rc" -ne 0 ] || ! grep -q '<body' "$tmp/dom.html"; then
  echo "SKIP: $browser could not run here (exit $rc); its last words:"
  tail -5 "$tmp/chromium.err"
  exit 0
fi
body=$(grep -o '<body[^>]*>' "$tmp/dom.html" | head -1)
charts=$(grep -o '"id":"[a-z0-9-]*","title"' "$report/table-contact-feedback.html" | wc -l)
canvases=$(grep -o '<canvas' "$tmp/dom.html" | wc -l)
echo "chromium: $body, $canvases canvases for $charts charts"
if ! grep -q 'data-status="ok"' <<<"$body"; then echo "FAIL: the page script did not finish"; fail=1; fi
if ! grep -q 'data-js-errors="0"' <<<"$body"; then
  echo "FAIL: JavaScript errors: $(grep -o '<pre id="js-errors"[^<]*' "$tmp/dom.html")"
  fail=1
fi
if ! grep -q "data-charts=\"$charts\"" <<<"$body"; then echo "FAIL: not every chart was drawn"; fail=1; fi
# Among them Fig. 6: the avatar's q1 measured and predicted on the operator side.
if ! grep -q '"id":"predictive-model-right","title"' "$report/table-contact-feedback.html"; then
  echo "FAIL: no predictive-model chart (Fig. 6) on the page"
  fail=1
fi
# And Fig. 7: the wrist F/T force along the palm normal.
if ! grep -q '"id":"palm-normal-force","title"' "$report/table-contact-feedback.html"; then
  echo "FAIL: no palm-normal-force chart (Fig. 7) on the page"
  fail=1
fi
if [ "$charts" -lt 5 ] || [ "$canvases" -ne "$charts" ]; then
  echo "FAIL: expected one uPlot canvas per chart (at least 5 charts)"
  fail=1
fi
if grep -q 'Uncaught' "$tmp/chromium.err"; then
  echo "FAIL: the console shows an uncaught error:"
  grep 'Uncaught' "$tmp/chromium.err" | head -3
  fail=1
fi
# The index page's script (only the error hook) runs clean too.
timeout 120 "$browser" "${flags[@]}" --dump-dom "file://$report/index.html" >"$tmp/index_dom.html" 2>/dev/null
if ! grep -q 'data-status="ok"' "$tmp/index_dom.html" || grep -q 'data-js-errors="[1-9]' "$tmp/index_dom.html"; then
  echo "FAIL: index.html did not load cleanly"
  fail=1
fi

shot="$tmp/report.png"
timeout 120 "$browser" "${flags[@]}" --window-size=1280,2400 --screenshot="$shot" "$page" \
  >/dev/null 2>&1
# A PNG (its 8-byte signature) of a real page, not an empty one.
if [ "$(head -c 8 "$shot" 2>/dev/null | od -An -tx1 | tr -d ' \n')" != "89504e470d0a1a0a" ] ||
   [ "$(stat -c %s "$shot")" -lt 20000 ]; then
  echo "FAIL: no screenshot"
  fail=1
elif [ -n "${HIL_REPORT_ARTIFACTS:-}" ]; then
  mkdir -p "$HIL_REPORT_ARTIFACTS" && cp "$shot" "$report"/*.html "$HIL_REPORT_ARTIFACTS"/
fi
[ "$fail" -eq 0 ] && echo "report: pages written, drawn in $browser without errors, screenshot taken"
exit $fail
