#!/bin/sh
# SPDX-License-Identifier: MIT
# test_fault_worker.sh: faults of a worker, injected for real (issue 8).
# 1. The disk fills during the result write: the daemon's per-job file-size limit
#    (file_size_limit, RLIMIT_FSIZE of the worker) lets log.txt and report.json through but not
#    result.h5 (39 KB for quick.json; the limit is 20 KB). The job fails as system_error, no
#    result.h5 (and no temporary) is left, the daemon keeps serving, and an older job's result
#    is byte-identical to before (sha256) and the database passes PRAGMA integrity_check.
# 2. A worker killed by SIGSEGV (as a segfaulting solver would be) is failed / crashed with
#    the signal named; SIGKILL is covered by test_api_jobs.sh.
# 3. The per-job limits are applied to the worker process itself (RLIMIT_AS, RLIMIT_FSIZE,
#    RLIMIT_CORE = 0 read back from /proc/PID/limits) and shown in service-info.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
start_daemon "$D" --workers 1
submit "$SPECS/quick.json"
OLD=$JOB
expect "old job submitted" 202
check "old job succeeds" wait_state "$OLD" succeeded 60
SHA_OLD=$(sha256sum "$D/jobs/$OLD/result.h5" | cut -d' ' -f1)
stop_daemon

cat >"$TMP/limits.conf" <<CONF
file_size_limit = 20000
memory_limit = 2G
CONF
start_daemon "$D" --workers 1 --config "$TMP/limits.conf"
req GET /v1/service-info
check "service-info shows the file-size limit" [ "$(jf .limits.file_size_limit_bytes)" = 20000 ]
check "service-info shows the memory limit" [ "$(jf .limits.memory_limit_bytes)" = 2147483648 ]
submit "$SPECS/quick.json"
FULL=$JOB
check "job on a full disk fails" wait_state "$FULL" failed 60
req GET "/v1/jobs/$FULL"
check "failure.kind system_error" [ "$(jf .failure.kind)" = system_error ]
check "the log says why" sh -c "{ curl -s '$BASE/v1/jobs/$FULL/log'; curl -s '$BASE/v1/jobs/$FULL/files/stderr.txt'; } | tee $TMP/why | grep -qi 'file too large' || { cat $TMP/why; false; }"
check "exit code 4 recorded" [ "$(jf .exit.code)" = 4 ]
check "no result.h5 left" [ ! -e "$D/jobs/$FULL/result.h5" ]
check "no temporary left" sh -c "! ls -A '$D/jobs/$FULL' | grep -q tmp"
req GET "/v1/jobs/$FULL/result"
expect_problem "result of the failed job" 409
req GET /health
expect "daemon keeps serving" 200
curl -s -o "$TMP/old.h5" "$BASE/v1/jobs/$OLD/result"
check "older result intact (same sha256)" [ "$(sha256sum "$TMP/old.h5" | cut -d' ' -f1)" = "$SHA_OLD" ]
check "older result still opens" sh -c "h5ls '$TMP/old.h5' >/dev/null"
check "database integrity_check ok" [ "$(sqlite3 "$D/velum.db" 'PRAGMA integrity_check')" = ok ]
check "old job still succeeded" [ "$(job_field "$OLD" .state)" = succeeded ]

# 3. the limits are on the worker
stop_daemon
cat >"$TMP/limits2.conf" <<CONF
file_size_limit = 50M
memory_limit = 2G
CONF
start_daemon "$D" --workers 1 --config "$TMP/limits2.conf"
submit "$SPECS/slow.json"
SL=$JOB
check "slow job runs" wait_state "$SL" running 30
sleep 0.3
W=$(worker_pid "$SL")
check "worker found" [ -n "$W" ]
lim=/proc/$W/limits
check "RLIMIT_FSIZE on the worker" sh -c "grep '^Max file size' $lim | grep -q ' 52428800 *52428800 '"
check "RLIMIT_AS on the worker" sh -c "grep '^Max address space' $lim | grep -q ' 2147483648 *2147483648 '"
check "no core dumps from a worker" sh -c "grep '^Max core file size' $lim | grep -q ' 0 *0 '"
check "worker runs at nice 10" [ "$(ps -o ni= -p "$W" | tr -d ' ')" = 10 ]

# 2. SIGSEGV
kill -SEGV "$W"
check "SIGSEGV'd worker: failed" wait_state "$SL" failed 20
req GET "/v1/jobs/$SL"
check "failure.kind crashed" [ "$(jf .failure.kind)" = crashed ]
check "failure.detail names signal 11" sh -c "jq -r .failure.detail '$TMP/body' | grep -q 'signal 11'"
check "exit.signal 11" [ "$(jf .exit.signal)" = 11 ]
req GET /health
expect "daemon serves after the crash" 200
stop_daemon
check "clean stop" [ "$STOP_RC" = 0 ]
finish
