#!/bin/sh
# SPDX-License-Identifier: MIT
# test_openapi_proxy.sh: the daemon's requests and answers against docs/openapi.json, checked by
# Prism (npm @stoplight/prism-cli, `prism proxy`, validating requests and responses). The API
# tests of VELUM_PROXY_TESTS (default: basic, auth, jobs, security and the service suites:
# priority, roles, sweeps, retention, webhooks, history; meshes: every route, status and
# problem type they reach) run unchanged with VELUM_PROXY=1, so that lib.sh puts a Prism in front
# of every daemon they start and sends their requests through it (lib.sh's proxy_route says
# which few go straight to the daemon and why); each must still pass. Then the routes those
# tests do not use (the dashboard, this document, HEADs of non-JSON resources) go through the
# proxy here. tests/api/prism_log.py reads Prism's logs: 0 violations, counted as it says (a
# request violation that the daemon refused with a 4xx is a test sending bad input on purpose).
# Last, a negative control: against a copy of the document whose Job schema lacks a property
# the daemon sends, the same check must count violations.
. "$(dirname "$0")/lib.sh"
. "$(dirname "$0")/npm.sh"
need_npm

TESTS=${VELUM_PROXY_TESTS:-test_api_basic test_api_auth test_api_jobs test_security test_api_priority test_api_roles test_api_sweeps test_api_retention test_api_webhooks test_api_history test_api_meshes}
# The suites run VELUM_PROXY_JOBS at a time (default 3): each has its own daemon, proxy, ports
# and temporary folder, and most of their time is Prism starting and answering (waiting, not
# CPU), so three lanes take about a third of the time of one on two cores.
LANES=${VELUM_PROXY_JOBS:-3}
LOGS=""
running=""
for t in $TESTS; do
    log=$TMP/$t.prism.log
    LOGS="$LOGS $log"
    (VELUM_PROXY=1 VELUM_PROXY_LOG=$log sh "$ROOT/tests/api/$t.sh" >"$TMP/$t.out" 2>&1
     echo $? >"$TMP/$t.rc") &
    running="$running $!"
    set -- $running
    if [ $# -ge "$LANES" ]; then
        wait "$1"
        shift
        running="$*"
    fi
done
wait
for t in $TESTS; do
    if [ "$(cat "$TMP/$t.rc")" = 0 ]; then
        ok "$t passes through the proxy ($(grep -c '^ok' "$TMP/$t.out") checks)"
    else
        fail "$t through the proxy: $(grep -v '^ok' "$TMP/$t.out" | head -n 20)"
    fi
    sed -n '/^proxy:/,$p' "$TMP/$t.out" | grep -v 'checks passed'
done

# the routes the suites above do not reach
export VELUM_PROXY=1 VELUM_PROXY_LOG=$TMP/own.prism.log
LOGS="$LOGS $VELUM_PROXY_LOG"
start_daemon "$TMP/d"
for p in / /ui/app.js /ui/app.css /v1/openapi.json /metrics; do
    req GET "$p"
    expect "GET $p via the proxy" 200
    E=$(hdr ETag)
    if [ -n "$E" ]; then
        req GET "$p" -H "If-None-Match: $E"
        expect "GET $p If-None-Match" 304
    fi
done
for p in / /ui/app.js /metrics; do
    req HEAD "$p"
    expect "HEAD $p via the proxy" 200
done
req GET /ui/nothing.js
expect_problem "an unknown dashboard file" 404
submit "$SPECS/quick.json"
expect "submit" 202
wait_state "$JOB" succeeded 60 >/dev/null
for p in log result files/preview.svg files/result.xdmf; do
    req HEAD "/v1/jobs/$JOB/$p"
    expect "HEAD $p via the proxy" 200
done
proxy_settle
stop_daemon

if /usr/bin/python3 "$ROOT/tests/api/prism_log.py" "$ROOT/docs/openapi.json" $LOGS >"$TMP/summary"; then
    ok "prism: 0 violations"
else
    fail "prism counted violations"
fi
cat "$TMP/summary"

# negative control: the same check fails when the document and the daemon disagree
mkdir -p "$TMP/bad"
jq '.components.schemas.Job.properties |= del(.attempt)' "$ROOT/docs/openapi.json" >"$TMP/bad/openapi.json"
PROXY_DOC=$TMP/bad/openapi.json VELUM_PROXY_LOG=$TMP/bad.prism.log
export PROXY_DOC VELUM_PROXY_LOG
start_daemon "$TMP/d2"
submit "$SPECS/quick.json"
req GET "/v1/jobs/$JOB"
proxy_settle
if /usr/bin/python3 "$ROOT/tests/api/prism_log.py" "$TMP/bad/openapi.json" "$TMP/bad.prism.log" >"$TMP/bad.summary"; then
    fail "negative control: a Job without 'attempt' in the document went unnoticed: $(cat "$TMP/bad.summary"; tail -n 5 "$TMP/bad.prism.log")"
else
    ok "negative control: $(grep -c '^VIOLATION' "$TMP/bad.summary") violations when the document lacks Job.attempt"
fi
finish
