#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_priority.sh: job priorities. With one worker busy on a slow job, quick jobs of
# priorities 0, 5, -3, 5, 1000 are queued; once the slow job is canceled they run highest
# first and in submission order within one priority (read back from started_at in the
# database). Out-of-bounds and non-integer priorities are 422 invalid-job-option naming the
# parameter, and nothing is queued for them.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
start_daemon "$D" --workers 1
submit "$SPECS/slow.json"
A=$JOB
check "the slow job runs" wait_state "$A" running 10
P="0 5 -3 5 1000"
IDS=""
for pr in $P; do
    req POST "/v1/jobs?priority=$pr" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
    expect "submit priority $pr" 202
    IDS="$IDS $(jf .id)"
    check "priority $pr recorded" [ "$(jf .priority)" = "$pr" ]
done
req POST "/v1/jobs/$A/cancel"
expect "cancel the slow job" 202
for id in $IDS; do
    check "job $id succeeds" wait_state "$id" succeeded 30
done
set -- $IDS
# expected order: 1000 (5th), 5 (2nd), 5 (4th), 0 (1st), -3 (3rd)
want="$5 $2 $4 $1 $3"
got=$(sqlite3 "$D/velum.db" "SELECT id FROM jobs WHERE name='quick' AND priority IS NOT NULL ORDER BY started_ms, seq" | tr '\n' ' ' | sed 's/ $//')
check "claimed highest priority first, FIFO within one" [ "$got" = "$want" ]
req GET "/v1/jobs?limit=3"
check "the list shows priorities" [ "$(jq -r '.jobs[0].priority' "$TMP/body")" = 1000 ]

N0=$(sqlite3 "$D/velum.db" "SELECT count(*) FROM jobs")
for bad in 1001 -1001 high 1.5; do
    req POST "/v1/jobs?priority=$bad" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
    expect_problem "priority $bad" 422
    check "priority $bad: problem names the parameter" [ "$(jf '.errors[0].parameter')" = priority ]
done
check "the problem type" [ "$(jf .type)" = "urn:velum:problem:invalid-job-option" ]
check "nothing queued for a bad priority" [ "$(sqlite3 "$D/velum.db" "SELECT count(*) FROM jobs")" = "$N0" ]
stop_daemon
finish
