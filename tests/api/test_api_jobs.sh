#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_jobs.sh: jobs that run: progress (fraction, step, message, ETA) while running, the
# log readable and tail-able while the job runs, files listing what exists so far, 409 for
# result/report/DELETE of a running job, the queue-depth limit (503 + Retry-After), cancel of
# a queued job (200, canceled) and of a running one (202, canceling, then canceled with the
# solver's report), a worker killed with SIGKILL (failed / crashed), a worker stopped with
# SIGTERM from outside (failed / crashed), and the wall-time limit (failed / timeout).
# Long jobs are a real membrane spec on a 120 x 120 grid with a tolerance it cannot reach soon.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
# one attempt: a killed worker fails its job at once (with attempts left it is requeued:
# test_api_resume.sh)
start_daemon "$D" --workers 1 --max-queued 2 --cancel-grace 3 --max-attempts 1

submit "$SPECS/slow.json"
expect "submit slow job 1" 202
S1=$JOB
check "job 1 starts" wait_state "$S1" running 10
n=0
while [ $n -lt 100 ] && [ "$(job_field "$S1" '.progress.step')" = 0 ]; do
    n=$((n + 1))
    sleep 0.1
done
req GET "/v1/jobs/$S1"
check "progress fraction in (0,1)" [ "$(jf '.progress.fraction > 0 and .progress.fraction < 1')" = true ]
check "progress step > 0" [ "$(jf '.progress.step > 0')" = true ]
check "progress message" [ "$(jf '.progress.message | length > 0')" = true ]
check "progress updated_at" [ "$(jf '.progress.updated_at != null')" = true ]
check "ETA while running" [ "$(jf '.progress.eta_seconds | type')" = number ]
check "started_at while running" [ "$(jf '.started_at != null and .finished_at == null')" = true ]
req GET "/v1/jobs/$S1/log"
expect "log while running" 200
check "log has lines while running" [ -s "$TMP/body" ]
req GET "/v1/jobs/$S1/log" -H 'Range: bytes=-64'
expect "log tail while running" 206
check "tail is at most 64 bytes" [ "$(stat -c %s "$TMP/body")" -le 64 ]
req GET "/v1/jobs/$S1/files"
expect "files while running" 200
check "files lists log.txt while running" [ "$(jq '[.files[] | select(.name == "log.txt")] | length' "$TMP/body")" = 1 ]
check "no result.h5 while running" [ "$(jq '[.files[] | select(.name == "result.h5")] | length' "$TMP/body")" = 0 ]
req GET "/v1/jobs/$S1/result"
expect_problem "result while running" 409
req GET "/v1/jobs/$S1/report"
expect_problem "report while running" 409
req GET "/v1/jobs/$S1/files/result.h5"
expect_problem "files/result.h5 while running" 409
req DELETE "/v1/jobs/$S1"
expect_problem "delete a running job" 409

# the one worker is busy: two more wait, the third is refused
direct submit "$SPECS/slow.json" # its spec.json's bytes are checked below
expect "submit job 2 (queued)" 202
S2=$JOB
submit "$SPECS/slow.json"
expect "submit job 3 (queued)" 202
S3=$JOB
submit "$SPECS/slow.json"
expect_problem "queue full" 503
check "Retry-After" [ "$(hdr Retry-After)" = 5 ]
check "queue-full problem type" [ "$(jf .type)" = "urn:velum:problem:queue-full" ]
req GET /v1/service-info
check "service-info counts" [ "$(jf '.counts.running')/$(jf '.counts.queued')" = 1/2 ]

# a queued job's spec.json: no folder until a worker claims it; the row's spec is served
check "a queued job has no folder yet" [ ! -e "$D/jobs/$S2" ]
direct req GET "/v1/jobs/$S2/files"
expect "files of a queued job" 200
cp "$TMP/body" "$TMP/files-queued.json"
req GET "/v1/jobs/$S2/files"
expect "files of a queued job (through the proxy, if any)" 200
check "files of a queued job: spec.json with the body's sha256" [ "$(jq -r '.files[] | select(.name == "spec.json") | .sha256' "$TMP/files-queued.json")" = "$(sha256sum "$SPECS/slow.json" | cut -d' ' -f1)" ]
check "files of a queued job: spec.json's size" [ "$(jq -r '.files[] | select(.name == "spec.json") | .size' "$TMP/files-queued.json")" = "$(wc -c <"$SPECS/slow.json" | tr -d ' ')" ]
direct req GET "/v1/jobs/$S2/files/spec.json"
expect "spec.json of a queued job" 200
check "spec.json of a queued job is the body submitted" cmp -s "$TMP/body" "$SPECS/slow.json"
ET=$(hdr ETag)
req GET "/v1/jobs/$S2/files/spec.json" -H "If-None-Match: $ET"
expect "spec.json of a queued job, If-None-Match" 304
direct req GET "/v1/jobs/$S2/files/spec.json" -H 'Range: bytes=0-9'
expect "spec.json of a queued job, Range" 206
check "Range of the row's spec: the first 10 bytes" [ "$(cat "$TMP/body")" = "$(head -c 10 "$SPECS/slow.json")" ]
req GET "/v1/jobs/$S2/files/log.txt"
expect "log.txt of a queued job (empty)" 200

req POST "/v1/jobs/$S2/cancel"
expect "cancel a queued job" 200
check "queued job now canceled" [ "$(jf .state)" = canceled ]
check "canceled job is terminal" [ "$(jf .terminal)" = true ]
req POST "/v1/jobs/$S2/cancel"
expect_problem "cancel it again" 409
req GET "/v1/jobs/$S2/result"
expect_problem "result of a canceled job" 409

req POST "/v1/jobs/$S1/cancel"
expect "cancel a running job" 202
check "running job now canceling" [ "$(jf .state)" = canceling ]
check "cancel finishes" wait_state "$S1" canceled 10
req GET "/v1/jobs/$S1"
check "canceled by SIGTERM: solver exit 5" [ "$(jf .exit.code)" = 5 ]
check "the solver's report is summarised" [ "$(jf .summary.termination.reason)" = canceled ]
check "report.json written on cancel" [ -s "$D/jobs/$S1/report.json" ]
req GET "/v1/jobs/$S1/result"
expect_problem "result of a canceled job" 409

# job 3 now runs: kill its worker from outside
check "job 3 starts" wait_state "$S3" running 10
sleep 0.3
W3=$(worker_pid "$S3")
check "worker process found" [ -n "$W3" ]
kill -9 "$W3"
check "SIGKILLed worker: failed" wait_state "$S3" failed 10
req GET "/v1/jobs/$S3"
check "failure.kind crashed" [ "$(jf .failure.kind)" = crashed ]
check "failure.detail names the signal" sh -c "jq -r .failure.detail '$TMP/body' | grep -q 'signal 9'"
check "exit.signal 9" [ "$(jf .exit.signal)" = 9 ]

submit "$SPECS/slow.json"
S4=$JOB
check "job 4 starts" wait_state "$S4" running 10
sleep 0.3
W4=$(worker_pid "$S4")
kill -TERM "$W4"
check "SIGTERM from outside: failed" wait_state "$S4" failed 10
check "failure.kind crashed (outside SIGTERM)" [ "$(job_field "$S4" .failure.kind)" = crashed ]

req GET /metrics
check "metrics: crashed counted" grep -q 'velum_jobs_finished_total{state="failed",kind="crashed"} 2' "$TMP/body"
check "metrics: canceled counted" grep -q 'velum_jobs_finished_total{state="canceled",kind=""} 2' "$TMP/body"
stop_daemon
check "clean stop" [ "$STOP_RC" = 0 ]

# the wall-time limit
start_daemon "$D" --workers 1 --job-timeout 1.5 --cancel-grace 2
submit "$SPECS/slow.json"
S5=$JOB
check "over-time job fails" wait_state "$S5" failed 12
req GET "/v1/jobs/$S5"
check "failure.kind timeout" [ "$(jf .failure.kind)" = timeout ]
check "timeout detail" sh -c "jq -r .failure.detail '$TMP/body' | grep -q 'wall-time limit'"
stop_daemon
finish
