#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_roles.sh: named tokens with roles (tokens_file). A read token may GET but not
# submit, validate, cancel or delete (403 problem+json naming the token and its role, also
# for an upload, refused before its body is read); an unknown token is 401; a submit token
# submits (the job records its name), cancels its own job but not another token's, and may
# not delete; its max_queued cap answers 429 token-queue-full with Retry-After while other
# tokens still submit; an admin token cancels and deletes anything. A malformed tokens file
# stops the daemon at start with the file and line. The single-token mode (token_file) still
# works beside it: that token is `default`, an admin.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
cat >"$TMP/tokens" <<TOK
# name role secret [max_queued=N]
reader read reader-secret-0123456789
alice submit alice-secret-0123456789 max_queued=2
bob submit bob-secret-0123456789abc
root admin root-secret-0123456789ab
TOK
printf 'single-token-0123456789\n' >"$TMP/token"
start_daemon "$D" --workers 1 --tokens-file "$TMP/tokens" --token-file "$TMP/token"
J='Content-Type: application/json'
R='Authorization: Bearer reader-secret-0123456789'
A='Authorization: Bearer alice-secret-0123456789'
B='Authorization: Bearer bob-secret-0123456789abc'
X='Authorization: Bearer root-secret-0123456789ab'
S='Authorization: Bearer single-token-0123456789'
# wait_as ID STATE SECONDS: wait_state with the admin token.
wait_as() {
    n=0
    while [ $n -lt $(($3 * 10)) ]; do
        [ "$(curl -s -H "$X" "$BASE/v1/jobs/$1" | jq -r .state)" = "$2" ] && return 0
        n=$((n + 1))
        sleep 0.1
    done
    return 1
}

req GET /v1/service-info -H "$R"
expect "read token reads" 200
req GET /v1/jobs -H 'Authorization: Bearer nobody-secret-0123456789'
expect_problem "unknown token" 401
req POST /v1/jobs -H "$R" -H "$J" --data-binary "@$SPECS/quick.json"
expect_problem "read token submits" 403
check "403 type forbidden" [ "$(jf .type)" = urn:velum:problem:forbidden ]
check "403 names the token and role" [ "$(jf .token)/$(jf .role)" = reader/read ]
req POST /v1/validate -H "$R" -H "$J" --data-binary "@$SPECS/quick.json"
expect_problem "read token validates" 403

# alice's jobs: a slow one runs, then two fill her cap of 2 queued
req POST /v1/jobs -H "$A" -H "$J" --data-binary "@$SPECS/slow.json"
expect "alice submits" 202
AS=$(jf .id)
check "the job records the token name" [ "$(jf .token_name)" = alice ]
check "alice's slow job runs" wait_as "$AS" running 10
req POST /v1/jobs -H "$A" -H "$J" --data-binary "@$SPECS/quick.json"
A1=$(jf .id)
req POST /v1/jobs -H "$A" -H "$J" --data-binary "@$SPECS/quick.json"
expect "alice's second queued job" 202
req POST /v1/jobs -H "$A" -H "$J" --data-binary "@$SPECS/quick.json"
expect_problem "alice over her cap" 429
check "429 token-queue-full" [ "$(jf .type)/$(jf .max_queued)" = urn:velum:problem:token-queue-full/2 ]
check "429 has Retry-After" [ -n "$(hdr Retry-After)" ]
req POST /v1/jobs -H "$B" -H "$J" --data-binary "@$SPECS/quick.json"
expect "bob still submits" 202
BQ=$(jf .id)
check "bob's job is bob's" [ "$(jf .token_name)" = bob ]
req POST "/v1/jobs/$A1/cancel" -H "$R"
expect_problem "read token cancels" 403
req POST "/v1/jobs/$A1/cancel" -H "$B"
expect_problem "bob cancels alice's job" 403
check "alice's job untouched" [ "$(sqlite3 "$D/velum.db" "SELECT state FROM jobs WHERE id='$A1'")" = queued ]
req POST "/v1/jobs/$A1/cancel" -H "$A"
expect "alice cancels her own queued job" 200
req DELETE "/v1/jobs/$A1" -H "$A"
expect_problem "a submit token deletes" 403
req DELETE "/v1/jobs/$A1" -H "$X"
expect "admin deletes" 204
req POST "/v1/jobs/$AS/cancel" -H "$X"
expect "admin cancels alice's running job" 202
check "bob's job succeeds" wait_as "$BQ" succeeded 30
req POST /v1/jobs -H "$S" -H "$J" --data-binary "@$SPECS/quick.json"
expect "the single token still submits" 202
check "the single token is named default" [ "$(jf .token_name)" = default ]
req GET /v1/jobs -H "$S"
check "jobs list shows token names" [ "$(jq -r '[.jobs[].token_name] | unique | join(",")' "$TMP/body")" = alice,bob,default ]
stop_daemon

# a malformed tokens file stops the daemon at start
printf 'carol owner carol-secret-0123456789\n' >"$TMP/bad"
"$VELUMD" --data "$TMP/d2" --listen 127.0.0.1:0 --solver "$SOLVE" --tokens-file "$TMP/bad" >"$TMP/bad.log" 2>&1
check "bad tokens file: exit 2" [ $? = 2 ]
check "bad tokens file: names file and line" grep -q "bad:1: the role must be read, submit or admin" "$TMP/bad.log"
finish
