#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_recovery.sh: the daemon dies and comes back. kill -9 of velumd with one job running
# and one queued; its worker keeps running as a stray; a restart on the same data folder kills
# the stray (PID and start time match), requeues the running job with attempt + 1 and keeps the
# queued one. A second kill -9 while the job runs its last attempt fails it as `lost`. Every
# job is accounted for and none stays running; the queued job then runs to success and its
# result opens with h5ls. Then SIGTERM drains: new submissions get 503 draining, the running
# job is stopped after drain_timeout and requeued without counting an attempt, the daemon exits
# 0, and a restart runs the job again. Also: a second daemon on the same folder is refused.
# Last, kill -9 with a sweep half run (one job running, two queued) and webhook deliveries
# pending (their receiver down): after the restart the sweep's running job is requeued and
# every sweep job succeeds, and once the receiver is up every job's terminal event arrives
# (the ones queued before the kill included) with a valid signature.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
start_daemon "$D" --workers 1 --max-attempts 2
submit "$SPECS/slow.json"
A=$JOB
submit "$SPECS/medium.json"
B=$JOB
check "A runs" wait_state "$A" running 10
sleep 0.5
WA=$(worker_pid "$A")
check "A's worker found" [ -n "$WA" ]
kill -9 "$DPID"
wait "$DPID" 2>/dev/null
check "A's worker outlives the daemon (a stray)" kill -0 "$WA"
start_daemon "$D" --workers 1 --max-attempts 2
check "restart killed the stray" sh -c "! { [ -r /proc/$WA/stat ] && [ \"\$(cut -d')' -f2 /proc/$WA/stat | cut -d' ' -f2)\" != Z ]; }"
check "restart log names the recovery" grep -q 'event=recovered requeued=1 lost=0' "$D.log"
check "A requeued and running again" wait_state "$A" running 10
check "A is on attempt 2" [ "$(job_field "$A" .attempt)" = 2 ]
check "B still waits" [ "$(job_field "$B" .state)" = queued ]
sleep 0.5
WA2=$(worker_pid "$A")
kill -9 "$DPID"
wait "$DPID" 2>/dev/null
start_daemon "$D" --workers 1 --max-attempts 2
check "A failed after its last attempt" wait_state "$A" failed 10
check "A failure.kind lost" [ "$(job_field "$A" .failure.kind)" = lost ]
check "second stray killed too" sh -c "! { [ -r /proc/$WA2/stat ] && [ \"\$(cut -d')' -f2 /proc/$WA2/stat | cut -d' ' -f2)\" != Z ]; }"
check "B runs to success" wait_state "$B" succeeded 30
req GET /v1/jobs
check "every job accounted for, none running" [ "$(jq -c '[.jobs[] | .state] | sort' "$TMP/body")" = '["failed","succeeded"]' ]
curl -s -o "$TMP/b.h5" "$BASE/v1/jobs/$B/result"
check "B's result opens" sh -c "h5ls '$TMP/b.h5' | grep -q fields"

# one daemon per data folder
"$VELUMD" --data "$D" --listen 127.0.0.1:0 --solver "$SOLVE" >"$TMP/second.log" 2>&1
check "a second daemon on the same folder is refused" sh -c "[ $? -ne 0 ] && grep -q 'another velumd' '$TMP/second.log'"

# SIGTERM drains
stop_daemon
start_daemon "$D" --workers 1 --drain-timeout 1 --cancel-grace 3
submit "$SPECS/slow.json"
C=$JOB
check "C runs" wait_state "$C" running 10
ATT=$(job_field "$C" .attempt)
DRAINS=$(grep -c 'event=draining' "$D.log")
kill -TERM "$DPID"
# velumd logs event=draining as it starts refusing submissions (for drain_timeout and longer)
n=0
while [ "$(grep -c 'event=draining' "$D.log")" -le "$DRAINS" ] && [ $n -lt 100 ]; do
    n=$((n + 1))
    sleep 0.1
done
submit "$SPECS/quick.json"
expect_problem "submit while draining" 503
check "draining problem type" [ "$(jf .type)" = "urn:velum:problem:draining" ]
check "Retry-After while draining" [ -n "$(hdr Retry-After)" ]
wait "$DPID"
check "drained daemon exits 0" [ $? = 0 ]
check "drain log" grep -q 'event=job_requeued id='"$C"' reason=drain' "$D.log"
check "C queued again in the database, same attempt" [ "$(sqlite3 "$D/velum.db" "SELECT state||'/'||attempt FROM jobs WHERE id='$C'")" = "queued/$ATT" ]
start_daemon "$D" --workers 1
check "C runs again after the restart" wait_state "$C" running 10
req POST "/v1/jobs/$C/cancel"
expect "cancel C" 202
check "C canceled" wait_state "$C" canceled 10
stop_daemon

# kill -9 with a sweep in flight and webhook deliveries pending
printf 'hook-secret-0123456789\n' >"$TMP/secret"
printf 'webhook_secret_file = %s\nwebhook_retry_base = 0.2\nwebhook_retry_max = 0.5\n' "$TMP/secret" >"$TMP/hooks.conf"
HP=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
W=$TMP/w
start_daemon "$W" --workers 1 --config "$TMP/hooks.conf"
req POST "/v1/jobs?callback_url=http://127.0.0.1:$HP/hook" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
QH=$(jf .id)
check "a job with a callback succeeds, its receiver down" wait_state "$QH" succeeded 20
jq -n --slurpfile b "$SPECS/medium.json" --arg u "http://127.0.0.1:$HP/hook" '{base:$b[0], callback_url:$u,
    parameters:[{pointer:"/loads/0/value", values:[40, 50, 60]}]}' >"$TMP/sweep.json"
req POST /v1/sweeps -H 'Content-Type: application/json' --data-binary "@$TMP/sweep.json"
expect "a sweep of 3 with a callback" 202
SW=$(jf .id)
S0=$(sqlite3 "$W/velum.db" "SELECT id FROM jobs WHERE sweep_id='$SW' AND sweep_index=0")
check "the sweep's first job runs" wait_state "$S0" running 10
worker_pid "$S0" >/dev/null
kill -9 "$DPID"
wait "$DPID" 2>/dev/null
check "at the kill: sweep 1 running, 2 queued" [ "$(sqlite3 "$W/velum.db" "SELECT group_concat(state) FROM (SELECT state FROM jobs WHERE sweep_id='$SW' ORDER BY sweep_index)")" = running,queued,queued ]
check "at the kill: a delivery pending" [ "$(sqlite3 "$W/velum.db" "SELECT count(*) FROM deliveries WHERE job_id='$QH' AND state='pending'")" = 1 ]
start_daemon "$W" --workers 1 --config "$TMP/hooks.conf"
/usr/bin/python3 "$ROOT/tests/api/webhook_receiver.py" "$TMP/hooks.log" "$TMP/hooks.port" --port "$HP" --secret-file "$TMP/secret" &
PIDS="$PIDS $!"
n=0
while [ "$(curl -s "$BASE/v1/sweeps/$SW" | jq -r .terminal)" != true ] && [ $n -lt 600 ]; do n=$((n + 1)); sleep 0.1; done
check "every sweep job succeeded after the restart" [ "$(curl -s "$BASE/v1/sweeps/$SW" | jq -r .counts.succeeded)" = 3 ]
check "the one running at the kill ran again (attempt 2)" [ "$(job_field "$S0" .attempt)" = 2 ]
n=0
while [ "$(sqlite3 "$W/velum.db" "SELECT count(*) FROM deliveries WHERE state='pending'")" != 0 ] && [ $n -lt 100 ]; do n=$((n + 1)); sleep 0.1; done
ALL=$(sqlite3 "$W/velum.db" "SELECT id FROM jobs WHERE id='$QH' OR sweep_id='$SW' ORDER BY id" | tr '\n' ' ')
GOT=$(jq -r 'select(.event == "job.succeeded") | .body | fromjson | .job_id' "$TMP/hooks.log" 2>/dev/null | sort -u | tr '\n' ' ')
check "every job's terminal event arrived, none lost" [ "$GOT" = "$ALL" ]
check "all signed" [ "$(jq -s 'all(.signature_ok)' "$TMP/hooks.log")" = true ]
check "no delivery left pending or failed" [ "$(sqlite3 "$W/velum.db" "SELECT count(*) FROM deliveries WHERE state<>'delivered'")" = 0 ]
stop_daemon
finish
