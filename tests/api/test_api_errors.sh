#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_errors.sh: a server-side failure is a 500 internal-error problem for the client and,
# in the daemon's log, one internal_error line with what failed, the reason (path and errno
# text) and the trace of functions it passed (docs/dev/house.md, "Errors"). The failure is real:
# DATA/jobs is replaced by a plain file while the daemon runs, so that creating the job's folder
# fails with ENOTDIR; nothing is queued; once the folder is back, submissions work again.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
start_daemon "$D" --workers 1
submit "$SPECS/quick.json"
check "a first job is accepted" [ "$CODE" = 202 ]
check "it succeeds" wait_state "$JOB" succeeded 60
mv "$D/jobs" "$D/jobs.away"
: >"$D/jobs"
submit "$SPECS/quick.json"
expect_problem "job folder cannot be made" 500
check "problem type internal-error" [ "$(jf .type)" = urn:velum:problem:internal-error ]
check "the client is told what failed" sh -c "jq -r .detail '$TMP/body' | grep -q 'job folder failed'"
LINE=$(grep 'event=internal_error' "$D.log" | tail -n 1)
check "one internal_error line in the log" [ -n "$LINE" ]
check "it names the route and what failed" sh -c "echo '$LINE' | grep -q 'route=jobs what=\"job folder\"'"
check "it gives the reason with the path and errno text" sh -c "echo '$LINE' | grep -q 'msg=\"cannot create the job folder $D/jobs/[a-z0-9]*: Not a directory\"'"
check "it shows the trace" sh -c "echo '$LINE' | grep -q 'trace=\"h_submit:[0-9]*\"'"
req GET "/v1/jobs?limit=10"
check "nothing was queued" [ "$(jq '.jobs | length' "$TMP/body")" = 1 ]
rm -f "$D/jobs"
mv "$D/jobs.away" "$D/jobs"
submit "$SPECS/quick.json"
check "with the folder back, a job is accepted" [ "$CODE" = 202 ]
check "and succeeds" wait_state "$JOB" succeeded 60
stop_daemon
check "clean stop" [ "$STOP_RC" = 0 ]
finish
