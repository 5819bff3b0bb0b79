#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_retention.sh: removal of finished jobs' data. By age (retention_age 6 s, a pass
# every 0.2 s; the age is long enough that a poll through the validating proxy on a loaded
# machine still sees the quick job succeeded before it goes): a finished job's row and folder go (then 404), while a job running and one
# queued the whole time stay, and the metrics count it (reason age) and report the bytes the
# job folders hold (checked against du's apparent size). By size (retention_max_bytes = 2.5
# finished job folders): after three quick jobs the oldest one goes, the two newest stay.
# DELETE on a finished job is 204 then 404 (no tombstone is kept); on a running job 409, and
# it keeps running.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
printf 'retention_age = 6s\nretention_interval = 0.2\n' >"$TMP/age.conf"
start_daemon "$D" --workers 1 --config "$TMP/age.conf"
submit "$SPECS/quick.json"
Q=$JOB
check "quick job succeeds" wait_state "$Q" succeeded 20
check "the folder holds data before the age" [ -s "$D/jobs/$Q/result.h5" ]
submit "$SPECS/slow.json"
S=$JOB
check "slow job runs" wait_state "$S" running 10
submit "$SPECS/quick.json"
W=$JOB
check "a job waits queued" [ "$(job_field "$W" .state)" = queued ]
n=0
while [ -d "$D/jobs/$Q" ] && [ $n -lt 120 ]; do n=$((n + 1)); sleep 0.1; done
check "past the age: the folder is gone" [ ! -d "$D/jobs/$Q" ]
req GET "/v1/jobs/$Q"
expect_problem "past the age: the job is gone" 404
check "the row is gone" [ "$(sqlite3 "$D/velum.db" "SELECT count(*) FROM jobs WHERE id='$Q'")" = 0 ]
sleep 6.5
check "the running job is untouched" [ "$(job_field "$S" .state)" = running ]
check "the queued job is untouched" [ "$(job_field "$W" .state)" = queued ]
check "their folders stay" [ -d "$D/jobs/$S" ] && [ -d "$D/jobs/$W" ]
req GET /metrics
check "metrics: one removed by age" grep -q '^velum_jobs_removed_total{reason="age"} 1$' "$TMP/body"
got=$(sed -n 's/^velum_data_bytes //p' "$TMP/body")
want=$(find "$D/jobs" -type f -printf '%s\n' | awk '{s+=$1} END {print s+0}')
# the running job writes its log between the pass and this look, so allow what it wrote since
check "metrics: data bytes as measured ($got vs $want)" [ "$got" -gt 0 ] && [ "$got" -le "$want" ]
req DELETE "/v1/jobs/$S"
expect_problem "DELETE of a running job" 409
check "it keeps running" [ "$(job_field "$S" .state)" = running ]
req POST "/v1/jobs/$S/cancel"
check "canceled" wait_state "$S" canceled 20
check "the queued job then succeeds" wait_state "$W" succeeded 20
stop_daemon

# by size: keep 2.5 quick-job folders' worth
D2=$TMP/s
start_daemon "$D2" --workers 1
submit "$SPECS/quick.json"
wait_state "$JOB" succeeded 20
ONE=$(find "$D2/jobs/$JOB" -type f -printf '%s\n' | awk '{s+=$1} END {print s}')
stop_daemon
rm -rf "$D2"
LIMIT=$((ONE * 5 / 2))
printf 'retention_max_bytes = %s\nretention_interval = 0.2\n' "$LIMIT" >"$TMP/size.conf"
start_daemon "$D2" --workers 1 --config "$TMP/size.conf"
IDS=""
for k in 1 2 3; do
    submit "$SPECS/quick.json"
    IDS="$IDS $JOB"
    wait_state "$JOB" succeeded 20
    sleep 0.05
done
set -- $IDS
n=0
while [ -d "$D2/jobs/$1" ] && [ $n -lt 50 ]; do n=$((n + 1)); sleep 0.1; done
check "over the size: the oldest finished job is removed" [ ! -d "$D2/jobs/$1" ]
check "the two newest stay" [ -d "$D2/jobs/$2" ] && [ -d "$D2/jobs/$3" ]
req GET /metrics
check "metrics: one removed by size" grep -q '^velum_jobs_removed_total{reason="size"} 1$' "$TMP/body"
req DELETE "/v1/jobs/$2"
expect "DELETE of a finished job" 204
check "its folder is gone" [ ! -d "$D2/jobs/$2" ]
req GET "/v1/jobs/$2"
expect_problem "then 404 (no tombstone)" 404
req DELETE "/v1/jobs/$2"
expect_problem "DELETE again" 404
req GET /metrics
check "metrics: one removed by DELETE" grep -q '^velum_jobs_removed_total{reason="delete"} 1$' "$TMP/body"
stop_daemon
finish
