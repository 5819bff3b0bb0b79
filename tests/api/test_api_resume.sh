#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_resume.sh: a requeued job goes on from its checkpoint (docs/results.md,
# "Checkpoints"). A peridynamic job (a notched plate that tears, checkpoint_interval 0.3 s) runs
# under the real daemon:
# 1. kill -9 of the daemon at a random moment after the job's first checkpoint; the restart kills
#    the stray worker and requeues the job (attempt 2), which the worker resumes (--resume, since
#    a checkpoint is there): the job succeeds, its log and report say from which step, the job
#    resource's summary carries the same, and every result.h5 dataset is bitwise the one of an
#    uninterrupted velum-solve run of the same spec (h5same.py; wall_seconds aside).
# 2. The same after a drain: SIGTERM to the daemon stops the worker (SIGTERM, drain_timeout 1 s)
#    and requeues the job without counting an attempt; the restart resumes it.
# 3. A membrane job of one load step (tests/api/specs/mem_ckpt.json, about 1100 steps in 3.9 s,
#    checkpoint_interval 0.3 s: every checkpoint is inside its relaxation) requeued by a daemon
#    crash resumes from inside the load step, with the same checks as 1 against an uninterrupted
#    velum-solve run of its spec.
# 4. kill -9 of the worker alone, the daemon alive: the job is requeued with an attempt counted
#    (attempt 2 of --max-attempts 2) and resumes from its checkpoint, as in 1; a worker killed on
#    its last attempt fails the job as crashed.
. "$(dirname "$0")/lib.sh"
PY=/usr/bin/python3
SPEC=$SPECS/peri_ckpt.json

"$SOLVE" "$SPEC" --out "$TMP/ref" --quiet
check "uninterrupted run succeeds" [ -s "$TMP/ref/result.h5" ]

# wait_ckpt ID: until the job's folder has a checkpoint (up to 60 s), then a random 0-0.4 s more.
# The job runs about 3.5 s on one core of a 2-core test machine, so the kill or drain lands well
# before its end (a job that finished first would leave nothing to resume, and the test says so).
wait_ckpt() {
    n=0
    while [ ! -s "$D/jobs/$1/checkpoint.bin" ] && [ $n -lt 600 ]; do
        n=$((n + 1))
        sleep 0.1
    done
    sleep "0.$(($(od -An -N1 -tu1 /dev/urandom | tr -d ' ') % 5))"
    [ -s "$D/jobs/$1/checkpoint.bin" ]
}

wait_attempt() { # ID N: until the job's attempt is N (up to 10 s)
    n=0
    while [ "$(curl -s "$BASE/v1/jobs/$1" | jq -r .attempt)" != "$2" ] && [ $n -lt 100 ]; do
        n=$((n + 1))
        sleep 0.1
    done
    [ $n -lt 100 ]
}

resumed_ok() { # ID label [REFERENCE_DIR]
    REF=${3:-$TMP/ref}
    check "$2: job succeeds" wait_state "$1" succeeded 120
    check "$2: the log says it resumed" grep -q 'resumed from the checkpoint at step' "$D/jobs/$1/log.txt"
    req GET "/v1/jobs/$1"
    STEP=$(jf '.summary.checkpoint.resumed_from.step')
    check "$2: the job resource says from which step ($STEP)" sh -c "[ '$STEP' -ge 0 ] 2>/dev/null"
    check "$2: report.json says the same" [ "$(jq -r .checkpoint.resumed_from.step "$D/jobs/$1/report.json")" = "$STEP" ]
    check "$2: result bitwise the uninterrupted run's" $PY "$ROOT/tests/api/h5same.py" "$REF/result.h5" "$D/jobs/$1/result.h5"
    check "$2: no checkpoint or journal left" sh -c "[ ! -e '$D/jobs/$1/checkpoint.bin' ] && [ ! -e '$D/jobs/$1/.frames.journal' ]"
}

# 1. daemon crash
D=$TMP/d
start_daemon "$D" --workers 1 --max-attempts 3
submit "$SPEC"
A=$JOB
check "A runs" wait_state "$A" running 20
check "A wrote a checkpoint" wait_ckpt "$A"
worker_pid "$A" >/dev/null
check "A still running when the daemon is killed" [ "$(curl -s "$BASE/v1/jobs/$A" | jq -r .state)" = running ]
kill -9 "$DPID"
wait "$DPID" 2>/dev/null
start_daemon "$D" --workers 1 --max-attempts 3
check "A requeued (attempt 2)" sh -c "[ \"\$(curl -s '$BASE/v1/jobs/$A' | jq -r .attempt)\" = 2 ]"
resumed_ok "$A" "after a daemon crash"

# 2. drain with SIGTERM
stop_daemon
start_daemon "$D" --workers 1 --drain-timeout 1 --cancel-grace 3
submit "$SPEC"
B=$JOB
check "B runs" wait_state "$B" running 20
check "B wrote a checkpoint" wait_ckpt "$B"
worker_pid "$B" >/dev/null
check "B still running when the drain starts" [ "$(curl -s "$BASE/v1/jobs/$B" | jq -r .state)" = running ]
kill -TERM "$DPID"
wait "$DPID"
check "drained daemon exits 0" [ $? = 0 ]
check "B requeued by the drain" grep -q 'event=job_requeued id='"$B"' reason=drain' "$D.log"
start_daemon "$D" --workers 1
resumed_ok "$B" "after a drain"

# 3. a membrane job of one load step resumes inside it
"$SOLVE" "$SPECS/mem_ckpt.json" --out "$TMP/mref" --quiet
check "uninterrupted membrane run succeeds" [ -s "$TMP/mref/result.h5" ]
submit "$SPECS/mem_ckpt.json"
C=$JOB
check "C runs" wait_state "$C" running 20
check "C wrote a checkpoint" wait_ckpt "$C"
worker_pid "$C" >/dev/null
check "C still running when the daemon is killed" [ "$(curl -s "$BASE/v1/jobs/$C" | jq -r .state)" = running ]
kill -9 "$DPID"
wait "$DPID" 2>/dev/null
start_daemon "$D" --workers 1
resumed_ok "$C" "membrane, one load step" "$TMP/mref"
check "C resumed inside its load step" grep -q 'resumed from the checkpoint at step .*inside its relaxation' "$D/jobs/$C/log.txt"
check "C's report says within_load_step" [ "$(jq -r .checkpoint.resumed_from.within_load_step "$D/jobs/$C/report.json")" = true ]
stop_daemon

# 4. the worker killed alone
start_daemon "$D" --workers 1 --max-attempts 2
submit "$SPEC"
E=$JOB
check "E runs" wait_state "$E" running 20
check "E wrote a checkpoint" wait_ckpt "$E"
WE=$(worker_pid "$E")
check "E's worker found" [ -n "$WE" ]
check "E still running when its worker is killed" [ "$(curl -s "$BASE/v1/jobs/$E" | jq -r .state)" = running ]
kill -9 "$WE"
check "E requeued: the worker was killed" sh -c "n=0; while ! grep -q 'event=job_requeued id=$E reason=worker_killed exit=-1 signal=9' '$D.log' && [ \$n -lt 100 ]; do n=\$((n + 1)); sleep 0.1; done; [ \$n -lt 100 ]"
check "the daemon lives on" kill -0 "$DPID"
resumed_ok "$E" "after its worker was killed"
req GET "/v1/jobs/$E"
check "E took attempt 2 of 2" [ "$(jf .attempt)/$(jf .max_attempts)" = 2/2 ]
check "E's attempt 2 started a new worker" sh -c "grep -q 'event=job_started id=$E .*attempt=2' '$D.log'"

submit "$SPECS/slow.json"
F=$JOB
check "F runs" wait_state "$F" running 20
sleep 0.3
kill -9 "$(worker_pid "$F")"
check "F requeued after its first worker was killed" wait_attempt "$F" 2
check "F runs attempt 2" wait_state "$F" running 20
sleep 0.3
kill -9 "$(worker_pid "$F")"
check "F's last attempt killed: failed" wait_state "$F" failed 20
req GET "/v1/jobs/$F"
check "F failed as crashed after 2 attempts" [ "$(jf .failure.kind)/$(jf .attempt)" = crashed/2 ]
stop_daemon
finish
