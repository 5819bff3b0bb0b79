#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_errors.sh: a server-side failure is a 500 internal-error problem for the client and,
# in the daemon's log, one internal_error line with what failed, the reason and the trace of
# functions it passed (docs/dev/house.md, "Errors"); a failure where a claimed job's folder is
# made fails that job (system_error) with the reason (path and errno text) and its trace in the
# log. The failures are real: the commit of a submission fails at velumd's sqlite_commit fault
# site (armed for the first commit after the start, counted in a clean run), and DATA/jobs is
# replaced by a plain file while the daemon runs, so that making the job's folder at its claim
# fails with ENOTDIR. Nothing is queued by the refused submission; once the fault is gone or the
# folder is back, jobs work again.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
start_daemon "$D" --workers 1
submit "$SPECS/quick.json"
check "a first job is accepted" [ "$CODE" = 202 ]
check "it succeeds" wait_state "$JOB" succeeded 60

# the folder is made at claim: with DATA/jobs a plain file, the job is accepted and then fails
mv "$D/jobs" "$D/jobs.away"
: >"$D/jobs"
submit "$SPECS/quick.json"
expect "the submission needs no folder" 202
F=$JOB
check "the job fails at its claim" wait_state "$F" failed 60
check "failure kind system_error" [ "$(job_field "$F" .failure.kind)" = system_error ]
LINE=$(grep 'event=spawn_failed' "$D.log" | tail -n 1)
check "one spawn_failed line in the log" [ -n "$LINE" ]
check "it gives the reason with the path and errno text" sh -c "echo '$LINE' | grep -q 'reason=\"cannot create the folder $D/jobs/$F: Not a directory\"'"
check "it shows the trace" sh -c "echo '$LINE' | grep -q 'trace=\"srv_mkdirs:[0-9]* <- ensure_spec:[0-9]* <- spawn:[0-9]* <- local_start:[0-9]*\"'"
rm -f "$D/jobs"
mv "$D/jobs.away" "$D/jobs"
submit "$SPECS/quick.json"
check "with the folder back, a job is accepted" [ "$CODE" = 202 ]
check "and succeeds" wait_state "$JOB" succeeded 60
stop_daemon
check "clean stop" [ "$STOP_RC" = 0 ]

# the commits a start makes on this data, then the next one (the submission's) fails
VELUM_FAULT_COUNTS=$TMP/counts start_daemon "$D" --workers 1
stop_daemon
K=$(($(awk '$1 == "sqlite_commit" {print $2}' "$TMP/counts") + 1))
VELUM_FAULT=sqlite_commit:$K start_daemon "$D" --workers 1
submit "$SPECS/quick.json"
expect_problem "the submission's commit fails" 500
check "problem type internal-error" [ "$(jf .type)" = urn:velum:problem:internal-error ]
check "the client is told what failed" sh -c "jq -r .detail '$TMP/body' | grep -q 'submit failed'"
LINE=$(grep 'event=internal_error' "$D.log" | tail -n 1)
check "one internal_error line in the log" [ -n "$LINE" ]
check "it names the route and what failed" sh -c "echo '$LINE' | grep -q 'route=jobs what=\"submit\"'"
check "it gives SQLite's reason" sh -c "echo '$LINE' | grep -q 'msg=\"[^\"]*commit[^\"]*\"'"
check "it shows the trace" sh -c "echo '$LINE' | grep -q 'trace=\"srv_sql_commit:[0-9]* <- srv_queue_submit_end:[0-9]*\"'"
stop_daemon
start_daemon "$D" --workers 1
req GET "/v1/jobs?limit=10"
check "nothing was queued" [ "$(jq '.jobs | length' "$TMP/body")" = 3 ]
submit "$SPECS/quick.json"
check "without the fault, a job is accepted" [ "$CODE" = 202 ]
check "and succeeds" wait_state "$JOB" succeeded 60
stop_daemon
check "clean stop" [ "$STOP_RC" = 0 ]
finish
