#!/bin/sh
# SPDX-License-Identifier: MIT
# test_dashboard.sh: the dashboard at / in a real headless Chromium (Debian's chromium, driven
# by puppeteer-core from npm) against a real velumd with a bearer token: tests/api/dashboard.mjs
# says what it checks. Also checks with curl what the browser is given: the page, script and
# style with the Content-Security-Policy, and no inline script or style in the page.
# VELUM_SCREENSHOTS=DIR writes a screenshot of each view there (docs/img/ for the docs).
. "$(dirname "$0")/lib.sh"
. "$(dirname "$0")/npm.sh"
need_npm
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
[ -x "$CHROMIUM" ] || { echo "skip: $CHROMIUM is not installed (config/packages/test.txt)"; exit 77; }

printf 'dash-token-0123456789abcdef\n' >"$TMP/token"
start_daemon "$TMP/d" --token-file "$TMP/token" --workers 2
req GET /
expect "GET / without a token (the page itself is open)" 200
check "text/html" [ "$(hdr Content-Type)" = "text/html; charset=utf-8" ]
CSP=$(hdr Content-Security-Policy)
check "CSP: nothing but this origin, no inline script" sh -c "echo \"\$0\" | grep -q \"script-src 'self';\" && ! echo \"\$0\" | grep -q unsafe" "$CSP"
check "no inline script or style in the page" sh -c "! grep -Eiq '<script>|<script [^>]*>[^<]|<style|style=| on[a-z]+=' '$TMP/body'"
for f in app.js app.css; do
    req GET "/ui/$f"
    expect "GET /ui/$f" 200
    check "CSP on $f" [ "$(hdr Content-Security-Policy)" = "$CSP" ]
done
check "the script never parses markup from data (no innerHTML, eval, document.write)" \
    sh -c "! grep -Eq 'innerHTML|outerHTML|insertAdjacentHTML|document\.write|eval\(|new Function' '$ROOT/server/ui/app.js'"
req GET /v1/jobs
expect_problem "the API itself still wants the token" 401

shots=""
if [ -n "${VELUM_SCREENSHOTS:-}" ]; then
    mkdir -p "$VELUM_SCREENSHOTS"
    shots=$(cd "$VELUM_SCREENSHOTS" && pwd)
fi
if CHROMIUM=$CHROMIUM node "$ROOT/tests/api/dashboard.mjs" "$BASE" dash-token-0123456789abcdef "$SPECS" $shots >"$TMP/browser.out" 2>&1; then
    ok "browser session ($(grep -c '^ok' "$TMP/browser.out") checks)"
else
    fail "browser session"
fi
cat "$TMP/browser.out"
finish
