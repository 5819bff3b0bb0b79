#!/bin/sh
# SPDX-License-Identifier: MIT
# test_openapi.sh: the OpenAPI document. docs/openapi.json is the merge of docs/openapi/*.json
# (config/openapi.py --check); velumd serves exactly those bytes at /v1/openapi.json with a
# strong ETag (304) under the token like every /v1 route; and Spectral (from npm, with the
# committed ruleset config/spectral.yaml: every rule of its OpenAPI set) finds 0 errors and
# 0 warnings in the served document, whose job spec is a $ref to the served JSON Schema
# (resolved over HTTP from the daemon). That every route is in the document and the reverse is
# the unit test test_srv_openapi; that the daemon's answers match it is test_openapi_proxy.sh.
. "$(dirname "$0")/lib.sh"
. "$(dirname "$0")/npm.sh"
need_npm

check "docs/openapi.json is the merge of docs/openapi/*.json" /usr/bin/python3 "$ROOT/config/openapi.py" --check

D=$TMP/d
start_daemon "$D"
req GET /v1/openapi.json
expect "GET /v1/openapi.json" 200
check "served bytes are docs/openapi.json" cmp -s "$TMP/body" "$ROOT/docs/openapi.json"
check "Content-Type" [ "$(hdr Content-Type)" = application/json ]
E=$(hdr ETag)
check "strong ETag" sh -c "echo '$E' | grep -Eq '^\"[0-9a-f]{32}\"\$'"
req GET /v1/openapi.json -H "If-None-Match: $E"
expect "If-None-Match" 304
req HEAD /v1/openapi.json
expect "HEAD" 200
check "job spec by reference to the served schema" \
    [ "$(jq -r '.components.schemas.JobSpec["$ref"]' "$ROOT/docs/openapi.json")" = schemas/job-spec.json ]
check "OpenAPI 3.1" [ "$(jq -r .openapi "$ROOT/docs/openapi.json")" = 3.1.0 ]

"$NPM_BIN/spectral" lint --ruleset "$ROOT/config/spectral.yaml" -F hint -f json \
    -o "$TMP/lint.json" "$BASE/v1/openapi.json" >"$TMP/lint.out" 2>&1
n=$(jq length "$TMP/lint.json" 2>/dev/null)
if [ "$n" = 0 ]; then
    ok "spectral: 0 errors, 0 warnings, 0 infos, 0 hints"
else
    fail "spectral found ${n:-?} problems: $(jq -c '.[] | {code, message, path}' "$TMP/lint.json" 2>/dev/null | head -20) $(tail -5 "$TMP/lint.out")"
fi

# with a token the document is served only with it
stop_daemon
printf 'doc-token-0123456789\n' >"$TMP/token"
start_daemon "$TMP/d2" --token-file "$TMP/token"
req GET /v1/openapi.json
expect_problem "no token" 401
req GET /v1/openapi.json -H 'Authorization: Bearer doc-token-0123456789'
expect "with the token" 200
finish
