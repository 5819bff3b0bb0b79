#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_auth.sh: with a token file configured, every /v1 request needs
# "Authorization: Bearer TOKEN": none, another scheme or a wrong token is 401 with
# WWW-Authenticate (also for uploads, refused before the body is read); the right token is
# served; /health and /metrics stay open. A config file sets the token file and is overridden
# by a flag. A token shorter than 16 characters is refused at start.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
printf 'tok-0123456789-abcdef\n' >"$TMP/token"
cat >"$TMP/velumd.conf" <<CONF
# test config
token_file = $TMP/token
workers = 3
max_queued = 77
CONF
start_daemon "$D" --config "$TMP/velumd.conf" --workers 1
req GET /v1/service-info
expect_problem "no credentials" 401
check "WWW-Authenticate" [ "$(hdr WWW-Authenticate)" = 'Bearer realm="velum"' ]
req GET /v1/service-info -H 'Authorization: Bearer tok-0123456789-abcdeX'
expect_problem "wrong token" 401
req GET /v1/service-info -H 'Authorization: Basic dG9rOnRvaw=='
expect_problem "other scheme" 401
req GET /v1/service-info -H 'Authorization: Bearer tok-0123456789-abcdef'
expect "right token" 200
check "auth shown in service-info" [ "$(jf .auth)" = bearer ]
check "config file applied (max_queued)" [ "$(jf .limits.max_queued)" = 77 ]
check "flag overrides the file (workers)" [ "$(jf .workers)" = 1 ]
req POST /v1/jobs -H 'Content-Type: application/json' --data-binary @"$SPECS/quick.json"
expect_problem "submit without token" 401
req POST /v1/jobs -H 'Authorization: Bearer tok-0123456789-abcdef' -H 'Content-Type: application/json' --data-binary @"$SPECS/quick.json"
expect "submit with token" 202
req GET /v1/nope
expect_problem "unknown path stays 404" 404
req GET /health
expect "health is open" 200
req GET /metrics
expect "metrics are open" 200
check "metrics count 401" grep -q 'velum_http_requests_total{code="401"} 4' "$TMP/body"
stop_daemon

printf 'short\n' >"$TMP/short"
"$VELUMD" --data "$D" --listen 127.0.0.1:0 --token-file "$TMP/short" >"$TMP/short.log" 2>&1
check "short token refused" sh -c "[ $? = 2 ] && grep -q 'shorter than 16' '$TMP/short.log'"
"$VELUMD" --data "$D" --bogus >"$TMP/bogus.log" 2>&1
check "unknown flag refused" sh -c "[ $? = 2 ] && grep -q 'unknown option' '$TMP/bogus.log'"
finish
